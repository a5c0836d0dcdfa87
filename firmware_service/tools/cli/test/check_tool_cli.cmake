# One tool's command line (ctest tool_cli.<tool>, firmware_service/tools/cli):
#   cmake -DTOOL=<binary> -DNAME=<name it reports> -DVERSION=<project version> -P check_tool_cli.cmake
# --help exits 0 and prints the usage and both flags on stdout; --version
# exits 0 and prints "<name> <version>"; an unknown option exits 2 (bad
# usage) with a message naming it and the usage on stderr.
function(fail what)
  message(FATAL_ERROR "${NAME}: ${what}")
endfunction()

execute_process(COMMAND ${TOOL} --help RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0)
  fail("--help exited ${rc}, not 0\n${out}${err}")
endif()
if(NOT out MATCHES "^usage: ${NAME} " OR NOT out MATCHES "--help" OR NOT out MATCHES "--version")
  fail("--help did not print 'usage: ${NAME} ...' listing --help and --version:\n${out}")
endif()

execute_process(COMMAND ${TOOL} --version RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(NOT rc EQUAL 0 OR NOT out STREQUAL "${NAME} ${VERSION}\n")
  fail("--version exited ${rc} printing '${out}${err}', not '${NAME} ${VERSION}'")
endif()

execute_process(COMMAND ${TOOL} --no-such-option RESULT_VARIABLE rc OUTPUT_VARIABLE out
                ERROR_VARIABLE err)
if(NOT rc EQUAL 2)
  fail("an unknown option exited ${rc}, not 2 (bad usage)\n${out}${err}")
endif()
if(NOT err MATCHES "^${NAME}: [^\n]*--no-such-option" OR NOT err MATCHES "\nusage: ${NAME} ")
  fail("an unknown option: stderr does not name it and show the usage:\n${err}")
endif()
message(STATUS "${NAME}: --help, --version and an unknown option behave")
