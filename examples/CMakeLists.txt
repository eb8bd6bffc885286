add_executable(c_host c_host/main.c)
target_link_libraries(c_host PRIVATE hilorl::hilorl)
add_executable(c_train c_host/train.c)
target_link_libraries(c_train PRIVATE hilorl::hilorl)
# examples/expert_predicates is a separate project built against the *installed* hilorl
# (find_package(hilorl)); the tests build it that way.
