add_executable(hilorl_nn_tests nn_test.cpp)
target_link_libraries(hilorl_nn_tests PRIVATE hilorl::nn GTest::gtest_main)
gtest_discover_tests(hilorl_nn_tests DISCOVERY_TIMEOUT 60)
