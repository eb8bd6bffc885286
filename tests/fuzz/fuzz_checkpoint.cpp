// Fuzz target: the checkpoint reader. The input is read three ways: as a checkpoint file
// (open_checkpoint: magic, version, size, checksum); sealed and opened again, which must give it
// back unchanged; and as a checkpoint's payload (past the checksum, which a fuzzer would rarely
// get right): the trainer's state header, whose stored config is then read as a run's config is.
// A rejected input must throw hilorl::Error; anything else is a finding.
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "hilorl/core/checkpoint.hpp"
#include "hilorl/core/error.hpp"
#include "hilorl/core/run_config.hpp"
#include "hilorl/core/trainer.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<uint8_t> bytes(data, data + size);
  try {
    (void)hilorl::open_checkpoint(bytes, "fuzz.bin");
  } catch (const hilorl::Error&) {
  }
  if (hilorl::open_checkpoint(hilorl::seal_checkpoint(bytes), "sealed.bin") != bytes) std::abort();
  try {
    const auto header = hilorl::Trainer::read_checkpoint_header(bytes, "payload.bin");
    (void)hilorl::complete_run_config(hilorl::parse_config(header.config, "payload.bin (its config)"), "payload.bin");
  } catch (const hilorl::Error&) {
  }
  return 0;
}
