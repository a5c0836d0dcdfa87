#!/usr/bin/env bash
# Every DDS domain a test opens comes from tests/dds_domains.cmake: no test
# source or CMakeLists names a domain id as a number. (Two tests on one
# domain see each other's writers when ctest runs them side by side.)
# Allowed: parse-only config tests (test_config.cpp), the serial soak and
# the serial semantic fuzzer, which pick their own documented ranges, and
# the out-of-range id that tests a refusal (kInvalidDomain), and a tool's
# required domain argument.
#   check_dds_domains.sh TESTS_DIR
set -euo pipefail
dir=$1
hits=$(grep -rnE '(domain_?[iI]d *= *[0-9]|--domain[" ]+[0-9]|kDomain[A-Za-z]* *= *[0-9]|start\([0-9]+\))' \
         "$dir" --include='*.cpp' --include='*.h' --include='*.sh' --include='CMakeLists.txt' |
       grep -vE '/test_config\.cpp:|/soak/|/fuzz/semantic/|kInvalidDomain|set by the required DOMAIN argument' || true)
if [ -n "$hits" ]; then
    echo "FAIL: DDS domain ids outside tests/dds_domains.cmake:"
    echo "$hits"
    exit 1
fi
echo "every test's DDS domain comes from tests/dds_domains.cmake"
