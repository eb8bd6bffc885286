# Small environments with a known answer, for fast tests of everything above them.
hilorl_add_plugin(hilorl_testenvs SOURCES waypoints.cpp)
