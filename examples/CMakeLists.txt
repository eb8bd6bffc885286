add_executable(c_host embed_c/step.c)
target_link_libraries(c_host PRIVATE hilorl::hilorl)
add_executable(c_train embed_c/train.c)
target_link_libraries(c_train PRIVATE hilorl::hilorl)
# examples/custom_predicates is a separate project built against the *installed* hilorl
# (find_package(hilorl)); the tests build it that way.
