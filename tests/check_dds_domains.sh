#!/usr/bin/env bash
# Every DDS domain a test opens comes from tests/dds_domains.cmake: no test
# source or CMakeLists names a domain id as a number. (Two tests on one
# domain see each other's writers when ctest runs them side by side.)
# Allowed: parse-only config tests (test_config.cpp), the serial soak (its
# own documented range), the out-of-range id that tests a refusal
# (kInvalidDomain), and a default that is always overwritten (a comment on
# the line says "set by the ...").
#   check_dds_domains.sh TESTS_DIR
set -euo pipefail
dir=$1
hits=$(grep -rnE '(domain_?[iI]d *= *[0-9]|--domain[" ]+[0-9]|kDomain[A-Za-z]* *= *[0-9]|start\([0-9]+\))' \
         "$dir" --include='*.cpp' --include='*.h' --include='*.sh' --include='CMakeLists.txt' |
       grep -vE '/test_config\.cpp:|/soak/|kInvalidDomain|// set by the ' || true)
if [ -n "$hits" ]; then
    echo "FAIL: DDS domain ids outside tests/dds_domains.cmake:"
    echo "$hits"
    exit 1
fi
echo "every test's DDS domain comes from tests/dds_domains.cmake"
