# planner.rules: a hand-written planner (ordered rules over the input predicates; learns nothing).
hilorl_add_plugin(hilorl_planner_rules SOURCES rules.cpp)
