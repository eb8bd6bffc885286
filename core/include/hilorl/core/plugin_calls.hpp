// Which plugin call each thread is in, so that a crash or a hang inside a plugin is reported by
// component and call instead of killing the process without a word; and the runtime checks of
// what plugins return (on by default).
#pragma once

#include <atomic>
#include <cstdint>

namespace hilorl {

// One thread's current call. Written by its own thread (relaxed stores: a few ns per call), read
// by the fatal-signal handler on that thread and by the watchdog thread.
struct CallRecord {
  std::atomic<const char*> component{nullptr};  // null: not inside a plugin call
  std::atomic<const char*> call{nullptr};
  std::atomic<uint64_t> serial{0};              // bumped at every call start: the watchdog sees progress
  std::atomic<uint64_t> episode{0};             // the environment's last reset seed on this thread
  std::atomic<uint64_t> step{0};                // steps since that reset
  std::atomic<bool> in_episode{false};
};

// This thread's record.
CallRecord& this_thread_calls();

// Marks a plugin call for its duration. `component` must outlive the call (the handle's id).
class PluginCall {
 public:
  PluginCall(const char* component, const char* call) : r_(this_thread_calls()) {
    r_.call.store(call, std::memory_order_relaxed);
    r_.component.store(component, std::memory_order_relaxed);
    r_.serial.fetch_add(1, std::memory_order_relaxed);
  }
  ~PluginCall() { r_.component.store(nullptr, std::memory_order_relaxed); }
  PluginCall(const PluginCall&) = delete;
  PluginCall& operator=(const PluginCall&) = delete;

 private:
  CallRecord& r_;
};

// On SIGSEGV, SIGBUS, SIGFPE, SIGILL and SIGABRT: print the signal and the plugin call the thread
// was in (component, call, episode seed and step) on stderr, then die of the signal as before.
void install_fatal_signal_report();

// A thread that ends the process (exit status 124) with the same report when one plugin call
// has run for more than `seconds` (0: no watchdog). Call once; later calls change the limit.
void start_call_watchdog(double seconds);

// The checks of plugin outputs (finite, in-bounds observations and rewards, predicates in
// [0, 1], finite logits and actions): on unless turned off (for benchmarks).
void set_output_checks(bool on);
bool output_checks();

}  // namespace hilorl
