# Runs PROGRAM --reject: a NaN primitive must be rejected with MESSAGE on stderr; with
# ABORT=ON (a build without exceptions) the program must also die by abort, not return.
execute_process(COMMAND ${PROGRAM} --reject RESULT_VARIABLE result ERROR_VARIABLE errors)
if(NOT errors MATCHES "${MESSAGE}")
    message(FATAL_ERROR "expected '${MESSAGE}' on stderr, got (result ${result}): ${errors}")
endif()
if(ABORT AND (result MATCHES "^[0-9]+$"))
    message(FATAL_ERROR "expected an abort, the program returned ${result}")
elseif(NOT ABORT AND NOT result EQUAL 0)
    message(FATAL_ERROR "expected the exception to be caught, got result ${result}")
endif()
message(STATUS "rejected (result ${result}): ${errors}")
