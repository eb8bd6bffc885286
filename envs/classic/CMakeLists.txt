# Small classic control environments for tests and learning checks: env.pendulum, env.reach.
hilorl_add_plugin(hilorl_classic SOURCES classic.cpp LIBRARIES hilorl::nn)
