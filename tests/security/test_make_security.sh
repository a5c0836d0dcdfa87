#!/usr/bin/env bash
# Tests deploy/security/make-security.sh: argument errors, the refusal to
# write into the source tree, the layout and file modes, signatures and
# chains, what each permissions document grants, idempotence and --renew.
#
#   test_make_security.sh MAKE_SECURITY_SH
set -uo pipefail
script="$1"
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT
failures=0
fail() { echo "FAIL: $*" >&2; failures=$((failures + 1)); }
expectExit() {  # code description command...
    local want="$1" what="$2"; shift 2
    "$@" >"${work}/out.txt" 2>&1
    local got=$?
    [[ ${got} -eq ${want} ]] || fail "${what}: exit ${got}, expected ${want}: $(cat "${work}/out.txt")"
}
sums() { (cd "$1" && find . -type f -print0 | sort -z | xargs -0 sha256sum; find . -type f -printf '%p %T@\n' | sort); }

# --- arguments
expectExit 2 "no --out" "${script}"
expectExit 2 "unknown argument" "${script}" --out "${work}/a" --bogus
expectExit 2 "reversed domain range" "${script}" --out "${work}/a" --domains 9-2
expectExit 2 "domain above 232" "${script}" --out "${work}/a" --domains 0-300
expectExit 2 "zero days" "${script}" --out "${work}/a" --days 0
expectExit 2 "identities outliving the CA" "${script}" --out "${work}/a" --days 400 --ca-days 300
expectExit 2 "renew of an unknown identity" "${script}" --out "${work}/a" --renew mallory
expectExit 2 "relative config root" "${script}" --out "${work}/a" --config-root etc/canopy
[[ ! -e "${work}/a" ]] || fail "a rejected run created its output directory"

# --- never into the source tree (the script's own checkout)
source_root="$(cd "$(dirname "${script}")/../.." && pwd -P)"
expectExit 1 "output inside the source tree" "${script}" --out "${source_root}/deploy/security/keys"
[[ ! -e "${source_root}/deploy/security/keys" ]] || fail "created keys inside the source tree"
grep -q "inside the source tree" "${work}/out.txt" || fail "no clear message for the source-tree refusal"

# --- a full run
out="${work}/creds"
expectExit 0 "first run" "${script}" --out "${out}" --domains 3-7
for f in ca/identity_ca.pem ca/identity_ca.key ca/permissions_ca.pem ca/permissions_ca.key \
         governance.xml governance.p7s; do
    [[ -s "${out}/${f}" ]] || fail "missing ${f}"
done
for name in canopyd planner; do
    for f in cert.pem key.pem identity_ca.pem permissions_ca.pem governance.p7s \
             permissions.xml permissions.p7s cyclonedds-security.xml; do
        [[ -s "${out}/${name}/${f}" ]] || fail "missing ${name}/${f}"
    done
    [[ "$(stat -c %a "${out}/${name}/key.pem")" == 600 ]] || fail "${name}/key.pem is not mode 600"
    openssl verify -CAfile "${out}/ca/identity_ca.pem" "${out}/${name}/cert.pem" >/dev/null 2>&1 ||
        fail "${name}/cert.pem does not verify against the identity CA"
    openssl verify -CAfile "${out}/ca/permissions_ca.pem" "${out}/${name}/cert.pem" >/dev/null 2>&1 &&
        fail "${name}/cert.pem verifies against the permissions CA (the two CAs must differ)"
    openssl smime -verify -in "${out}/${name}/permissions.p7s" -CAfile "${out}/ca/permissions_ca.pem" \
        -out "${work}/signed.xml" >/dev/null 2>&1 || fail "${name}/permissions.p7s signature does not verify"
    grep -q "<grant name=\"${name}\">" "${work}/signed.xml" || fail "${name}/permissions.p7s does not carry its grant"
    subject="$(openssl x509 -in "${out}/${name}/cert.pem" -noout -subject -nameopt RFC2253)"
    grep -qF "<subject_name>${subject#subject=}</subject_name>" "${out}/${name}/permissions.xml" ||
        fail "${name}: permissions subject differs from the certificate's (${subject})"
    grep -q "<id_range><min>3</min><max>7</max></id_range>" "${out}/${name}/permissions.xml" ||
        fail "${name}: permissions do not carry the domain range"
    # Every file the Cyclone config names exists.
    grep -o '>file:[^<]*<' "${out}/${name}/cyclonedds-security.xml" | sed 's/^>file://; s/<$//' | while read -r path; do
        [[ -f "${path}" ]] || echo "${path}"
    done >"${work}/missing.txt"
    [[ ! -s "${work}/missing.txt" ]] || fail "${name}: config names missing files: $(cat "${work}/missing.txt")"
done
openssl smime -verify -in "${out}/governance.p7s" -CAfile "${out}/ca/permissions_ca.pem" \
    -out /dev/null >/dev/null 2>&1 || fail "governance.p7s signature does not verify"
# A tampered document no longer verifies.
sed 's/<max>7</<max>99</' "${out}/canopyd/permissions.p7s" >"${work}/tampered.p7s"
openssl smime -verify -in "${work}/tampered.p7s" -CAfile "${out}/ca/permissions_ca.pem" \
    -out /dev/null >/dev/null 2>&1 && fail "a tampered permissions document still verifies"

# What is granted: canopyd publishes only, planner subscribes only, default deny.
grep -q "<publish>" "${out}/canopyd/permissions.xml" || fail "canopyd may not publish"
grep -q "<subscribe>" "${out}/canopyd/permissions.xml" && fail "canopyd may subscribe"
grep -q "<subscribe>" "${out}/planner/permissions.xml" || fail "planner may not subscribe"
grep -q "<publish>" "${out}/planner/permissions.xml" && fail "planner may publish"
for name in canopyd planner; do
    grep -q "<default>DENY</default>" "${out}/${name}/permissions.xml" || fail "${name}: default is not DENY"
done
gov="${out}/governance.xml"
grep -q "<allow_unauthenticated_participants>false<" "${gov}" || fail "governance allows unauthenticated participants"
grep -q "<enable_join_access_control>true<" "${gov}" || fail "governance: join access control off"
[[ "$(grep -c "<data_protection_kind>ENCRYPT<" "${gov}")" -eq 3 ]] || fail "governance: payloads not encrypted on every rule"
[[ "$(grep -c "<metadata_protection_kind>ENCRYPT<" "${gov}")" -eq 3 ]] || fail "governance: metadata not encrypted on every rule"
grep -q "<enable_read_access_control>false" "${gov}" && fail "governance: read access control off somewhere"
grep -q "<enable_write_access_control>false" "${gov}" && fail "governance: write access control off somewhere"
# Validity: the permissions end with the certificate.
not_after="$(openssl x509 -in "${out}/planner/cert.pem" -noout -enddate -dateopt iso_8601)"
not_after="${not_after#*=}"
grep -qF "<not_after>${not_after/ /T}</not_after>" "${out}/planner/permissions.xml" ||
    fail "planner permissions do not end with its certificate (${not_after})"
openssl x509 -in "${out}/planner/cert.pem" -noout -checkend $((300 * 86400)) >/dev/null ||
    fail "identity certificate valid for less than 300 days by default"
openssl x509 -in "${out}/ca/identity_ca.pem" -noout -checkend $((9 * 365 * 86400)) >/dev/null ||
    fail "CA certificate valid for less than 9 years by default"

# --- idempotence: a second run changes no file (content nor mtime)
sums "${out}" >"${work}/before.txt"
expectExit 0 "second run" "${script}" --out "${out}" --domains 3-7
sums "${out}" >"${work}/after.txt"
cmp -s "${work}/before.txt" "${work}/after.txt" || fail "second run changed files: $(diff "${work}/before.txt" "${work}/after.txt" | head -5)"

# --- a changed range re-signs the documents but keeps CA and identities
expectExit 0 "range change" "${script}" --out "${out}" --domains 3-8
cmp -s <(sha256sum <"${out}/ca/identity_ca.pem") <(grep ' ./ca/identity_ca.pem$' "${work}/before.txt" | cut -d' ' -f1 | sed 's/$/  -/') ||
    fail "range change replaced the identity CA"
grep -q "<max>8</max>" "${out}/planner/permissions.xml" || fail "range change not applied"
if ! openssl smime -verify -in "${out}/planner/permissions.p7s" -CAfile "${out}/ca/permissions_ca.pem" \
    -out "${work}/signed.xml" >/dev/null 2>&1 || ! grep -q "<max>8</max>" "${work}/signed.xml"; then
    fail "range change not re-signed"
fi

# --- --renew planner: new key and certificate for planner only
cp "${out}/planner/key.pem" "${work}/old-planner-key.pem"
cp "${out}/canopyd/key.pem" "${work}/old-canopyd-key.pem"
expectExit 0 "renew" "${script}" --out "${out}" --domains 3-8 --renew planner
cmp -s "${out}/planner/key.pem" "${work}/old-planner-key.pem" && fail "--renew planner kept the old key"
cmp -s "${out}/canopyd/key.pem" "${work}/old-canopyd-key.pem" || fail "--renew planner changed canopyd's key"
openssl verify -CAfile "${out}/ca/identity_ca.pem" "${out}/planner/cert.pem" >/dev/null 2>&1 ||
    fail "renewed planner certificate does not verify"

# --- a certificate from another CA is refused, with a message
expectExit 0 "second installation" "${script}" --out "${work}/other"
cp "${work}/other/planner/cert.pem" "${out}/planner/cert.pem"
expectExit 1 "foreign certificate in place" "${script}" --out "${out}" --domains 3-8
grep -q "not signed by" "${work}/out.txt" || fail "no clear message for a foreign certificate"

# --- --config-root: the config names the installed location
expectExit 0 "config root" "${script}" --out "${work}/other" --config-root /etc/canopy/security
grep -q "file:/etc/canopy/security/canopyd/cert.pem" "${work}/other/canopyd/cyclonedds-security.xml" ||
    fail "--config-root not used in the Cyclone config"

if [[ ${failures} -ne 0 ]]; then
    echo "${failures} check(s) failed" >&2
    exit 1
fi
echo "make-security.sh: all checks passed"
