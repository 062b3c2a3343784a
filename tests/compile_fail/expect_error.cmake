# Builds TARGET (which must fail to compile) and checks that the compiler's output matches REGEX.
execute_process(COMMAND ${CMAKE_COMMAND} --build ${BINARY_DIR} --target ${TARGET} --config ${CONFIG}
                RESULT_VARIABLE result OUTPUT_VARIABLE out ERROR_VARIABLE err)
if(result EQUAL 0)
  message(FATAL_ERROR "${TARGET} compiled, but it must be rejected")
endif()
if(NOT "${out}${err}" MATCHES "${REGEX}")
  message(FATAL_ERROR "${TARGET} failed to compile, but the message does not name '${REGEX}':\n${out}${err}")
endif()
message(STATUS "${TARGET} was rejected and the message names '${REGEX}'")
