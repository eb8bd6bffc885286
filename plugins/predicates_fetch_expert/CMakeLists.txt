# The Fetch expert pack: predicates.fetch_expert (the paper's Eq. 5) and policy.fetch_scripted.
# It shares only the header-only scripted controller with envs/fetch; no library.
hilorl_add_plugin(hilorl_predicates_fetch_expert SOURCES fetch_expert.cpp)
target_include_directories(hilorl_predicates_fetch_expert PRIVATE ${CMAKE_SOURCE_DIR}/envs/fetch/include)
