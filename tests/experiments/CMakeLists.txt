# The experiments of docs/experiments with tiny budgets (the real runs are not tests).
add_test(NAME experiments_smoke
         COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/smoke.sh $<TARGET_FILE:hilorl> ${CMAKE_SOURCE_DIR}/docs/experiments
                 ${CMAKE_CURRENT_BINARY_DIR}/smoke)
