# DDPG tests: through the C ABI (the built plugins, loaded by the core) and on the engine directly.
set(_ddpg_defs
  HILORL_DDPG_SO="$<TARGET_FILE:hilorl_policy_ddpg>"
  HILORL_CLASSIC_SO="$<TARGET_FILE:hilorl_classic>")

add_executable(hilorl_ddpg_tests ddpg_test.cpp)
target_link_libraries(hilorl_ddpg_tests PRIVATE hilorl_ddpg_engine hilorl::core GTest::gtest_main)
target_compile_definitions(hilorl_ddpg_tests PRIVATE ${_ddpg_defs})
add_dependencies(hilorl_ddpg_tests hilorl_policy_ddpg hilorl_classic)
gtest_discover_tests(hilorl_ddpg_tests DISCOVERY_TIMEOUT 60)

# Pendulum swing-up on three seeds (about 10 s in Release on one core, so it runs by default).
add_executable(hilorl_ddpg_pendulum_test pendulum_test.cpp)
target_link_libraries(hilorl_ddpg_pendulum_test PRIVATE hilorl::core GTest::gtest_main)
target_compile_definitions(hilorl_ddpg_pendulum_test PRIVATE ${_ddpg_defs})
add_dependencies(hilorl_ddpg_pendulum_test hilorl_policy_ddpg hilorl_classic)
gtest_discover_tests(hilorl_ddpg_pendulum_test DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
