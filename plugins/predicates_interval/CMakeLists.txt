# predicates.interval: the paper's generic input module (transform + interval binning, flags).
hilorl_add_plugin(hilorl_predicates_interval SOURCES interval.cpp)
