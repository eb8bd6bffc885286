// A shared library that is not a plugin: it has no hlr_plugin_entry.
extern "C" __attribute__((visibility("default"))) int not_a_plugin(void) { return 42; }
