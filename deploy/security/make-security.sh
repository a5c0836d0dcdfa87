#!/usr/bin/env bash
# make-security.sh: creates the DDS Security credentials of a Canopy
# installation with openssl (docs/security.md).
#
#   make-security.sh --out DIR [--config-root DIR] [--domains MIN-MAX]
#                    [--topic-prefix canopy] [--days N] [--ca-days N]
#                    [--renew NAME]...
#
# Creates in DIR (never inside the source tree):
#   ca/identity_ca.pem, ca/identity_ca.key        identity CA (signs identities)
#   ca/permissions_ca.pem, ca/permissions_ca.key  permissions CA (signs the documents)
#   governance.xml, governance.p7s                who must authenticate, what is encrypted
#   <name>/  for canopyd and planner:
#     cert.pem, key.pem                           the identity (EC P-256)
#     identity_ca.pem, permissions_ca.pem,
#     governance.p7s                              copies: <name>/ is installed alone
#     permissions.xml, permissions.p7s            what this identity may publish/subscribe
#     cyclonedds-security.xml                     Cyclone <Security> section (absolute paths)
#
# Idempotent: existing CAs and identities are kept; documents are re-signed
# and configs rewritten only when their content changes, so a second run with
# the same arguments changes no file. --renew NAME issues NAME a new key and
# certificate (rotation); removing DIR/ca starts a new trust root.
#
# Exit status: 0 success, 1 openssl or file error, 2 bad arguments.
set -euo pipefail

kScriptDir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd -P)"
readonly kScriptDir
# Run from a source checkout (deploy/security/ of the tree): never write there.
kSourceRoot="$(cd "${kScriptDir}/../.." && pwd -P)"
[[ -f "${kSourceRoot}/CMakeLists.txt" && -d "${kSourceRoot}/deploy/security" ]] || kSourceRoot=""
readonly kSourceRoot
readonly kCurve="prime256v1"  # Cyclone 0.10 accepts RSA-2048 or EC P-256; EC handshakes are faster

out=""
configRoot=""
domains="0-0"
topicPrefix="canopy"
days=365
caDays=3650
renew=()

die() { echo "make-security.sh: $*" >&2; exit 1; }
usage() {
    awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "${BASH_SOURCE[0]}" >&2
    exit 2
}
badArg() { echo "make-security.sh: $*" >&2; echo "run with --help for usage" >&2; exit 2; }

while [[ $# -gt 0 ]]; do
    case "$1" in
        --out) [[ $# -ge 2 ]] || badArg "--out needs a directory"; out="$2"; shift 2 ;;
        --config-root) [[ $# -ge 2 ]] || badArg "--config-root needs a directory"; configRoot="$2"; shift 2 ;;
        --domains) [[ $# -ge 2 ]] || badArg "--domains needs MIN-MAX"; domains="$2"; shift 2 ;;
        --topic-prefix) [[ $# -ge 2 ]] || badArg "--topic-prefix needs a name"; topicPrefix="$2"; shift 2 ;;
        --days) [[ $# -ge 2 ]] || badArg "--days needs a number"; days="$2"; shift 2 ;;
        --ca-days) [[ $# -ge 2 ]] || badArg "--ca-days needs a number"; caDays="$2"; shift 2 ;;
        --renew) [[ $# -ge 2 ]] || badArg "--renew needs an identity name"; renew+=("$2"); shift 2 ;;
        -h|--help) usage ;;
        *) badArg "unknown argument '$1'" ;;
    esac
done

[[ -n "${out}" ]] || badArg "--out DIR is required"
[[ "${domains}" =~ ^([0-9]+)-([0-9]+)$ ]] || badArg "--domains '${domains}': expected MIN-MAX, e.g. 0-0"
readonly domainMin="${BASH_REMATCH[1]}" domainMax="${BASH_REMATCH[2]}"
# 232 is the largest domain id Cyclone's default port mapping allows.
(( 10#${domainMin} <= 10#${domainMax} && 10#${domainMax} <= 232 )) ||
    badArg "--domains '${domains}': need MIN <= MAX <= 232"
[[ "${days}" =~ ^[1-9][0-9]*$ ]] || badArg "--days '${days}': expected a positive number of days"
[[ "${caDays}" =~ ^[1-9][0-9]*$ ]] || badArg "--ca-days '${caDays}': expected a positive number of days"
(( caDays >= days )) || badArg "--ca-days ${caDays} is shorter than --days ${days}: identities would outlive their CA"
[[ "${topicPrefix}" =~ ^[A-Za-z0-9_][A-Za-z0-9_/]*$ ]] ||
    badArg "--topic-prefix '${topicPrefix}': letters, digits, '_' and '/' only"
[[ -z "${configRoot}" || "${configRoot}" == /* ]] ||
    badArg "--config-root '${configRoot}': must be an absolute path"
command -v openssl >/dev/null || die "openssl not found (apt-get install openssl)"

identities=(canopyd planner)
for name in "${renew[@]}"; do
    [[ " ${identities[*]} " == *" ${name} "* ]] || badArg "--renew '${name}': not one of: ${identities[*]}"
done

# True if `path` lies in a CMake build tree (a folder with CMakeCache.txt
# between it and the source root): build folders are not part of the repository.
inBuildTree() {
    local dir="$1"
    while [[ "${dir}" != "${kSourceRoot}" && "${dir}" != / ]]; do
        [[ -f "${dir}/CMakeCache.txt" ]] && return 0
        dir="$(dirname "${dir}")"
    done
    return 1
}

# Checked before anything is created: keys never go into the repository.
resolved="$(realpath -m -- "${out}")" || die "cannot resolve output directory '${out}'"
if [[ -n "${kSourceRoot}" && "${resolved}/" == "${kSourceRoot}/"* ]] && ! inBuildTree "${resolved}"; then
    die "output directory '${resolved}' is inside the source tree ${kSourceRoot}: keys never go into the repository (use a folder outside it, or a build folder)"
fi
mkdir -p "${resolved}" || die "cannot create output directory '${resolved}'"
out="$(cd "${resolved}" && pwd -P)"
[[ -n "${configRoot}" ]] || configRoot="${out}"
configRoot="${configRoot%/}"

umask 077  # private keys and everything next to them: owner only
work="$(mktemp -d)"
trap 'rm -rf "${work}"' EXIT

# Runs openssl, showing its own message only on failure.
ossl() {
    if ! openssl "$@" >"${work}/openssl.log" 2>&1; then
        cat "${work}/openssl.log" >&2
        die "openssl $1 failed (arguments: $*)"
    fi
}

# Replaces `target` by `candidate` only if they differ. Returns 0 if replaced.
installIfChanged() {
    local candidate="$1" target="$2" mode="$3"
    if [[ -f "${target}" ]] && cmp -s "${candidate}" "${target}"; then
        return 1
    fi
    install -m "${mode}" "${candidate}" "${target}"
    echo "  wrote ${target}"
}

# --- Certificate authorities -------------------------------------------------
makeCa() {
    local base="$1" commonName="$2" keyUsage="$3"
    if [[ -f "${base}.pem" && -f "${base}.key" ]]; then
        ossl x509 -in "${base}.pem" -noout -checkend 0 ||
            die "${base}.pem has expired: move ${out}/ca away to start a new trust root (docs/security.md, rotation)"
        return
    fi
    [[ ! -e "${base}.pem" && ! -e "${base}.key" ]] ||
        die "only one of ${base}.pem and ${base}.key exists: restore the other or remove both"
    ossl genpkey -algorithm EC -pkeyopt "ec_paramgen_curve:${kCurve}" -out "${base}.key"
    ossl req -new -x509 -sha256 -days "${caDays}" -key "${base}.key" -out "${base}.pem" \
        -subj "/O=Canopy/CN=${commonName}" \
        -addext "basicConstraints=critical,CA:TRUE,pathlen:0" \
        -addext "keyUsage=critical,${keyUsage}" \
        -addext "subjectKeyIdentifier=hash"
    chmod 0600 "${base}.key"
    chmod 0644 "${base}.pem"
    echo "  created ${base}.pem (valid ${caDays} days)"
}

mkdir -p "${out}/ca"
makeCa "${out}/ca/identity_ca" "Canopy Identity CA" "keyCertSign,cRLSign"
# The permissions CA signs the S/MIME documents itself: digitalSignature.
makeCa "${out}/ca/permissions_ca" "Canopy Permissions CA" "keyCertSign,cRLSign,digitalSignature"

# --- Documents ---------------------------------------------------------------
# Signs `xml` into `p7s` (S/MIME multipart/signed, signer certificate included)
# unless p7s already holds a valid signature of exactly this document.
signDocument() {
    local xml="$1" p7s="$2"
    if [[ -f "${p7s}" ]] &&
        openssl smime -verify -in "${p7s}" -CAfile "${out}/ca/permissions_ca.pem" \
            -out "${work}/signed.txt" >/dev/null 2>&1; then
        # -text adds a "Content-Type: text/plain" header and a blank line.
        if tail -n +3 "${work}/signed.txt" | tr -d '\r' | cmp -s - "${xml}"; then
            return
        fi
    fi
    ossl smime -sign -text -in "${xml}" -out "${work}/new.p7s" \
        -signer "${out}/ca/permissions_ca.pem" -inkey "${out}/ca/permissions_ca.key"
    install -m 0644 "${work}/new.p7s" "${p7s}"
    echo "  signed ${p7s}"
}

domainsXml() {
    printf '        <domains>\n          <id_range><min>%s</min><max>%s</max></id_range>\n        </domains>\n' \
        "${domainMin}" "${domainMax}"
}

# Every topic of the domain is protected the same way: only authenticated
# participants, permissions checked for every reader and writer, discovery,
# liveliness, submessages and payloads encrypted (AES-GCM) and authenticated.
# The second rule catches all other topics, so nothing is ever sent in clear.
topicRule() {
    cat <<EOF
          <topic_rule>
            <topic_expression>$1</topic_expression>
            <enable_discovery_protection>true</enable_discovery_protection>
            <enable_liveliness_protection>true</enable_liveliness_protection>
            <enable_read_access_control>true</enable_read_access_control>
            <enable_write_access_control>true</enable_write_access_control>
            <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
            <data_protection_kind>ENCRYPT</data_protection_kind>
          </topic_rule>
EOF
}

{
    cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Canopy DDS Security governance, generated by make-security.sh (docs/security.md). -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="https://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
EOF
    domainsXml
    cat <<EOF
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
EOF
    topicRule "${topicPrefix}/*"
    topicRule "rt/${topicPrefix}/*"
    topicRule "*"
    cat <<EOF
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
EOF
} >"${work}/governance.xml"
installIfChanged "${work}/governance.xml" "${out}/governance.xml" 0644 || true
signDocument "${out}/governance.xml" "${out}/governance.p7s"

# --- Identities --------------------------------------------------------------
makeIdentity() {
    local name="$1" dir="${out}/$1"
    mkdir -p "${dir}"
    local forced=0
    [[ " ${renew[*]} " == *" ${name} "* ]] && forced=1
    if [[ -f "${dir}/cert.pem" && -f "${dir}/key.pem" ]] && (( ! forced )); then
        openssl verify -CAfile "${out}/ca/identity_ca.pem" "${dir}/cert.pem" >/dev/null 2>&1 ||
            die "${dir}/cert.pem is not signed by ${out}/ca/identity_ca.pem (or has expired): re-issue it with --renew ${name}"
        return
    fi
    ossl genpkey -algorithm EC -pkeyopt "ec_paramgen_curve:${kCurve}" -out "${work}/key.pem"
    ossl req -new -key "${work}/key.pem" -out "${work}/req.csr" -subj "/O=Canopy/CN=${name}"
    printf 'basicConstraints=critical,CA:FALSE\nkeyUsage=critical,digitalSignature,keyAgreement\nsubjectKeyIdentifier=hash\nauthorityKeyIdentifier=keyid\n' \
        >"${work}/ext.cnf"
    ossl x509 -req -sha256 -days "${days}" -in "${work}/req.csr" -set_serial "0x$(openssl rand -hex 16)" \
        -CA "${out}/ca/identity_ca.pem" -CAkey "${out}/ca/identity_ca.key" \
        -extfile "${work}/ext.cnf" -out "${work}/cert.pem"
    install -m 0600 "${work}/key.pem" "${dir}/key.pem"
    install -m 0644 "${work}/cert.pem" "${dir}/cert.pem"
    echo "  issued ${dir}/cert.pem (valid ${days} days)"
}

# CCYY-MM-DDThh:mm:ssZ of a certificate's notBefore / notAfter.
certDate() {
    local which="$1" cert="$2" value
    value="$(openssl x509 -in "${cert}" -noout "-${which}" -dateopt iso_8601)" ||
        die "cannot read the ${which} of ${cert}"
    value="${value#*=}"
    echo "${value/ /T}"
}

# The topics a role may publish and subscribe (fnmatch patterns).
topicsXml() {
    local indent="          "
    printf '%s<topics>\n%s  <topic>%s/*</topic>\n%s  <topic>rt/%s/*</topic>\n%s</topics>\n' \
        "${indent}" "${indent}" "${topicPrefix}" "${indent}" "${topicPrefix}" "${indent}"
}

writePermissions() {
    local name="$1" dir="${out}/$1" subject notBefore notAfter
    subject="$(openssl x509 -in "${dir}/cert.pem" -noout -subject -nameopt RFC2253)" ||
        die "cannot read the subject of ${dir}/cert.pem"
    subject="${subject#subject=}"
    notBefore="$(certDate startdate "${dir}/cert.pem")"
    notAfter="$(certDate enddate "${dir}/cert.pem")"
    {
        cat <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- Permissions of '${name}', generated by make-security.sh (docs/security.md).
     Valid as long as its identity certificate. -->
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="https://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${name}">
      <subject_name>${subject}</subject_name>
      <validity>
        <not_before>${notBefore}</not_before>
        <not_after>${notAfter}</not_after>
      </validity>
      <allow_rule>
EOF
        domainsXml
        # canopyd publishes Canopy's topics; the planner only subscribes.
        # Anything else: default DENY.
        if [[ "${name}" == canopyd ]]; then
            echo "        <publish>"; topicsXml; echo "        </publish>"
        else
            echo "        <subscribe>"; topicsXml; echo "        </subscribe>"
        fi
        cat <<EOF
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
EOF
    } >"${work}/permissions.xml"
    installIfChanged "${work}/permissions.xml" "${dir}/permissions.xml" 0644 || true
    signDocument "${dir}/permissions.xml" "${dir}/permissions.p7s"
}

# Cyclone DDS 0.10 configuration fragment: the <Security> section alone, to be
# listed after the network configuration in CYCLONEDDS_URI (comma separated).
writeCycloneConfig() {
    local name="$1" dir="${out}/$1" root="${configRoot}/$1"
    cat >"${work}/cyclonedds-security.xml" <<EOF
<?xml version="1.0" encoding="UTF-8"?>
<!-- DDS Security for '${name}', generated by make-security.sh (docs/security.md).
     Use after the network configuration, e.g.
     CYCLONEDDS_URI=file:///etc/canopy/cyclonedds-loopback.xml,file://${root}/cyclonedds-security.xml -->
<CycloneDDS xmlns="https://cdds.io/config">
  <Domain id="any">
    <Security>
      <Authentication>
        <Library path="dds_security_auth" initFunction="init_authentication" finalizeFunction="finalize_authentication"/>
        <IdentityCA>file:${root}/identity_ca.pem</IdentityCA>
        <IdentityCertificate>file:${root}/cert.pem</IdentityCertificate>
        <PrivateKey>file:${root}/key.pem</PrivateKey>
      </Authentication>
      <AccessControl>
        <Library path="dds_security_ac" initFunction="init_access_control" finalizeFunction="finalize_access_control"/>
        <PermissionsCA>file:${root}/permissions_ca.pem</PermissionsCA>
        <Governance>file:${root}/governance.p7s</Governance>
        <Permissions>file:${root}/permissions.p7s</Permissions>
      </AccessControl>
      <Cryptographic>
        <Library path="dds_security_crypto" initFunction="init_crypto" finalizeFunction="finalize_crypto"/>
      </Cryptographic>
    </Security>
  </Domain>
</CycloneDDS>
EOF
    installIfChanged "${work}/cyclonedds-security.xml" "${dir}/cyclonedds-security.xml" 0644 || true
}

for name in "${identities[@]}"; do
    makeIdentity "${name}"
    dir="${out}/${name}"
    installIfChanged "${out}/ca/identity_ca.pem" "${dir}/identity_ca.pem" 0644 || true
    installIfChanged "${out}/ca/permissions_ca.pem" "${dir}/permissions_ca.pem" 0644 || true
    installIfChanged "${out}/governance.p7s" "${dir}/governance.p7s" 0644 || true
    writePermissions "${name}"
    writeCycloneConfig "${name}"
done

echo "make-security.sh: credentials in ${out} (domains ${domainMin}-${domainMax}, topics ${topicPrefix}/* and rt/${topicPrefix}/*)"
