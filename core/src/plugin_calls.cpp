#include "hilorl/core/plugin_calls.hpp"

#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <cstring>
#include <mutex>
#include <thread>

namespace hilorl {

namespace {

// Records live in a fixed table so the watchdog can scan them without locks; a thread takes a
// free slot on its first plugin call and gives it back when it ends.
constexpr int kSlots = 256;
CallRecord g_slots[kSlots];
std::atomic<bool> g_used[kSlots];
thread_local CallRecord* t_record = nullptr;  // read by the signal handler: set before any call

struct SlotLease {
  int index = -1;
  CallRecord spare;  // when every slot is taken: still recorded, not watched
  CallRecord* claim() {
    for (int i = 0; i < kSlots; ++i) {
      bool free = false;
      if (g_used[i].compare_exchange_strong(free, true)) {
        index = i;
        g_slots[i].component = nullptr;
        g_slots[i].in_episode = false;
        return &g_slots[i];
      }
    }
    return &spare;
  }
  ~SlotLease() {
    if (index >= 0) {
      g_slots[index].component = nullptr;
      g_used[index] = false;
    }
    t_record = nullptr;
  }
};

std::atomic<bool> g_checks{true};

// Async-signal-safe output: write(2) of pieces, numbers formatted by hand.
struct Out {
  char buf[1024];
  size_t n = 0;
  void put(const char* s) {
    while (s && *s && n < sizeof buf - 1) buf[n++] = *s++;
  }
  void put(uint64_t v) {
    char d[24];
    int k = 0;
    do d[k++] = char('0' + v % 10), v /= 10;
    while (v);
    while (k && n < sizeof buf - 1) buf[n++] = d[--k];
  }
  void flush() {
    buf[n++] = '\n';
    for (size_t off = 0; off < n;) {
      ssize_t w = ::write(2, buf + off, n - off);
      if (w <= 0) break;
      off += static_cast<size_t>(w);
    }
  }
};

void describe(Out& o, const CallRecord* r) {
  const char* component = r ? r->component.load(std::memory_order_relaxed) : nullptr;
  if (!component) {
    o.put(" outside any plugin call");
    return;
  }
  o.put(" in plugin component '");
  o.put(component);
  o.put("', call ");
  o.put(r->call.load(std::memory_order_relaxed));
  if (r->in_episode.load(std::memory_order_relaxed)) {
    o.put(" (episode seed ");
    o.put(r->episode.load(std::memory_order_relaxed));
    o.put(", step ");
    o.put(r->step.load(std::memory_order_relaxed));
    o.put(")");
  }
}

const char* signal_name(int sig) {
  switch (sig) {
    case SIGSEGV: return "SIGSEGV (invalid memory access)";
    case SIGBUS: return "SIGBUS (bus error)";
    case SIGFPE: return "SIGFPE (arithmetic error)";
    case SIGILL: return "SIGILL (illegal instruction)";
    case SIGABRT: return "SIGABRT (abort)";
    default: return "a fatal signal";
  }
}

void on_fatal_signal(int sig) {
  Out o;
  o.put("hilorl: fatal signal ");
  o.put(signal_name(sig));
  describe(o, t_record);
  o.flush();
  // SA_RESETHAND restored the default action: die of the same signal.
  ::raise(sig);
}

std::mutex g_watchdog_mutex;
std::atomic<double> g_watchdog_seconds{0};
bool g_watchdog_started = false;

void watchdog_loop() {
  uint64_t seen[kSlots] = {};
  double stuck[kSlots] = {};
  const auto tick = std::chrono::milliseconds(250);
  for (;;) {
    std::this_thread::sleep_for(tick);
    const double limit = g_watchdog_seconds.load();
    for (int i = 0; i < kSlots; ++i) {
      const CallRecord& r = g_slots[i];
      const uint64_t serial = r.serial.load(std::memory_order_relaxed);
      if (!g_used[i].load(std::memory_order_relaxed) || !r.component.load(std::memory_order_relaxed) || serial != seen[i]) {
        seen[i] = serial;
        stuck[i] = 0;
        continue;
      }
      stuck[i] += 0.25;
      if (limit > 0 && stuck[i] > limit) {
        Out o;
        o.put("hilorl: watchdog: no progress for ");
        o.put(static_cast<uint64_t>(limit));
        o.put(" s");
        describe(o, &r);
        o.put("; stopping (raise --call-timeout, or 0 to disable)");
        o.flush();
        ::_exit(124);
      }
    }
  }
}

}  // namespace

CallRecord& this_thread_calls() {
  if (!t_record) {
    thread_local SlotLease lease;
    t_record = lease.claim();
  }
  return *t_record;
}

void install_fatal_signal_report() {
  // The handler may run on a thread whose stack overflowed: give the main thread a spare one.
  static char alt[64 * 1024];
  stack_t ss{};
  ss.ss_sp = alt;
  ss.ss_size = sizeof alt;
  sigaltstack(&ss, nullptr);
  struct sigaction sa{};
  sa.sa_handler = on_fatal_signal;
  sa.sa_flags = SA_RESETHAND | SA_ONSTACK;
  sigemptyset(&sa.sa_mask);
  for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT}) sigaction(sig, &sa, nullptr);
  this_thread_calls();  // the main thread's record exists before any call
}

void start_call_watchdog(double seconds) {
  std::lock_guard<std::mutex> lock(g_watchdog_mutex);
  g_watchdog_seconds = seconds;
  if (seconds > 0 && !g_watchdog_started) {
    g_watchdog_started = true;
    std::thread(watchdog_loop).detach();
  }
}

void set_output_checks(bool on) { g_checks = on; }
bool output_checks() { return g_checks.load(std::memory_order_relaxed); }

}  // namespace hilorl
