# planner.mlp: the neural baseline planner (an MLP over the input predicates), on core/nn.
hilorl_add_plugin(hilorl_planner_mlp SOURCES mlp.cpp LIBRARIES hilorl::nn)
