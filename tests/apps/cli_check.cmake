# Runs one command and checks its exit code AND its output (stdout + stderr together):
#   cmake -DCMD="prog@@arg1@@arg2" -DEXPECT_EXIT="0" [-DEXPECT_REGEX=..] [-DFORBID_REGEX=..]
#         [-DREQUIRE_PATH=..] [-DSHORT_ERROR=1] -P cli_check.cmake
# EXPECT_EXIT is a regular expression for the exit code ("0", "2", "0|2"). REQUIRE_PATH missing:
# prints "SKIPPED: ..." (the test's SKIP_REGULAR_EXPRESSION; CMake 3.25 has no exit code for -P scripts). SHORT_ERROR: a failing command must print
# exactly one `dkvins: error:` line of at most 200 characters (paths
# counted as one).
if(DEFINED REQUIRE_PATH AND NOT EXISTS "${REQUIRE_PATH}")
  message("SKIPPED: ${REQUIRE_PATH} not found (shared data absent)")
  return()
endif()
string(REPLACE "@@" ";" cmd "${CMD}")
execute_process(COMMAND ${cmd} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err)
set(all "${out}${err}")
message("--- exit ${rc}\n--- stdout\n${out}--- stderr\n${err}---")
if(NOT "${rc}" MATCHES "^(${EXPECT_EXIT})$")
  message(FATAL_ERROR "exit code ${rc}, expected ${EXPECT_EXIT}")
endif()
if(DEFINED EXPECT_REGEX AND NOT "${all}" MATCHES "${EXPECT_REGEX}")
  message(FATAL_ERROR "output does not match '${EXPECT_REGEX}'")
endif()
if(DEFINED FORBID_REGEX AND NOT "${FORBID_REGEX}" STREQUAL "" AND "${all}" MATCHES "${FORBID_REGEX}")
  message(FATAL_ERROR "output matches the forbidden '${FORBID_REGEX}'")
endif()
if(SHORT_ERROR AND NOT "${rc}" STREQUAL "0")
  string(REGEX MATCHALL "dkvins: error:" errors "${err}")
  list(LENGTH errors n)
  if(NOT n EQUAL 1)
    message(FATAL_ERROR "expected one `dkvins: error:` line, got ${n}")
  endif()
  # Paths are as long as the user's folders make them: count them as one character.
  string(REGEX MATCH "dkvins: error:[^\n]*" line "${err}")
  string(REGEX REPLACE "/[^ ():,;]+" "P" short "${line}")
  string(LENGTH "${short}" len)
  if(len GREATER 200)
    message(FATAL_ERROR "the error line has ${len} characters without its paths (at most 200)")
  endif()
endif()
