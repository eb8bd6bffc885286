// Helpers shared by the checks: outcomes, seeded inputs, boxes, ELF symbol listing, context envs.
#include <elf.h>

#include <charconv>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "kit.hpp"

namespace hilorl::conformance {

Status run_guarded(Context& ctx, const std::function<void()>& body, std::string& reason) {
  try {
    body();
    reason = ctx.note;
    return Status::Pass;
  } catch (const Outcome& o) {
    reason = o.reason;
    return o.status;
  } catch (const std::exception& e) {
    reason = e.what();
    return Status::Fail;
  }
}

const char* status_name(Status s) {
  switch (s) {
    case Status::Pass: return "pass";
    case Status::Fail: return "fail";
    case Status::Crash: return "crash";
    case Status::Timeout: return "timeout";
    case Status::Skip: return "skip";
    case Status::Warn: return "warn";
  }
  return "fail";
}

void fail(const std::string& why) { throw Outcome{Status::Fail, why}; }
void skip(const std::string& why) { throw Outcome{Status::Skip, why}; }
void warn(const std::string& why) { throw Outcome{Status::Warn, why}; }

Rng Context::rng(const std::string& salt) const {
  uint64_t h = 1469598103934665603ull;  // FNV-1a of the salt, so every check has its own stream
  for (unsigned char c : salt) h = (h ^ c) * 1099511628211ull;
  return Rng(Rng::derive(opt.seed, h));
}

std::string fmt(double v) {
  char buf[64];
  auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}

long first_difference(const std::vector<double>& a, const std::vector<double>& b) {
  size_t n = std::min(a.size(), b.size());
  for (size_t i = 0; i < n; ++i)
    if (std::memcmp(&a[i], &b[i], sizeof(double)) != 0) return static_cast<long>(i);
  return a.size() == b.size() ? -1 : static_cast<long>(n);
}

hlr_box OwnedBox::view() {
  ptrs.clear();
  for (const auto& n : names) ptrs.push_back(n.c_str());
  return hlr_box{sizeof(hlr_box), static_cast<uint32_t>(low.size()), low.data(), high.data(), ptrs.data()};
}

OwnedBox synthetic_box(uint32_t dim, double lo, double hi, const std::string& prefix) {
  OwnedBox b;
  for (uint32_t i = 0; i < dim; ++i) {
    b.low.push_back(lo);
    b.high.push_back(hi);
    b.names.push_back(prefix + std::to_string(i));
  }
  return b;
}

OwnedBox copy_box(const hlr_box& src) {
  OwnedBox b;
  for (uint32_t i = 0; i < src.dim; ++i) {
    b.low.push_back(src.low[i]);
    b.high.push_back(src.high[i]);
    b.names.emplace_back(src.names && src.names[i] ? src.names[i] : "x" + std::to_string(i));
  }
  return b;
}

void sample_box(Rng& r, const hlr_box& b, double* out) {
  for (uint32_t i = 0; i < b.dim; ++i) {
    double lo = b.low[i], hi = b.high[i];
    if (std::isfinite(lo) && std::isfinite(hi)) out[i] = r.uniform(lo, hi);
    else if (std::isfinite(lo)) out[i] = lo + std::fabs(10 * r.normal());
    else if (std::isfinite(hi)) out[i] = hi - std::fabs(10 * r.normal());
    else out[i] = 10 * r.normal();
  }
}

std::string status_text(hlr_status s) {
  static const char* names[] = {"HLR_OK", "HLR_ERR_INVALID_ARGUMENT", "HLR_ERR_BUFFER_TOO_SMALL", "HLR_ERR_UNSUPPORTED",
                                "HLR_ERR_STATE", "HLR_ERR_CORRUPT", "HLR_ERR_NUMERIC", "HLR_ERR_INTERNAL"};
  if (s >= 0 && s <= 7) return names[s];
  return "status " + std::to_string(s);
}

std::vector<std::string> search_path_plugins(const std::string& tested_plugin) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::path tested = fs::weakly_canonical(tested_plugin, ec);
  std::vector<std::string> out;
  for (const auto& dir : Registry::search_path()) {
    std::vector<std::string> files;
    if (fs::is_directory(dir, ec)) {
      for (const auto& f : fs::directory_iterator(dir, ec))
        if (f.path().extension() == ".so") files.push_back(f.path().string());
    } else if (fs::is_regular_file(dir, ec)) {
      files.push_back(dir);
    }
    std::sort(files.begin(), files.end());
    for (const auto& f : files)
      if (fs::weakly_canonical(f, ec) != tested) out.push_back(f);
  }
  return out;
}

std::vector<const ComponentRecord*> EnvSource::envs(const Context& ctx) {
  std::vector<const ComponentRecord*> out;
  if (ctx.registry)
    for (const auto& c : ctx.registry->components())
      if (c.component->kind == HLR_KIND_ENV) out.push_back(&c);
  if (!registry) {
    registry = std::make_unique<Registry>();
    for (const auto& f : search_path_plugins(ctx.opt.plugin)) {
      try {
        registry->load_file(f);
      } catch (const std::exception&) {
        // A broken neighbour (or a duplicate id) is not this plugin's problem.
      }
    }
  }
  for (const auto& c : registry->components())
    if (c.component->kind == HLR_KIND_ENV) out.push_back(&c);
  return out;
}

// ---------------------------------------------------------------- ELF dynamic symbols

namespace {
template <class Ehdr, class Shdr, class Sym>
std::vector<std::string> elf_symbols(const std::vector<char>& f, const std::string& path) {
  auto need = [&](uint64_t off, uint64_t len) {
    if (off > f.size() || len > f.size() - off) throw Error(path + ": truncated ELF file");
  };
  need(0, sizeof(Ehdr));
  Ehdr eh;
  std::memcpy(&eh, f.data(), sizeof eh);
  need(eh.e_shoff, uint64_t(eh.e_shnum) * sizeof(Shdr));
  std::vector<Shdr> sh(eh.e_shnum);
  if (eh.e_shnum) std::memcpy(sh.data(), f.data() + eh.e_shoff, eh.e_shnum * sizeof(Shdr));
  std::vector<std::string> out;
  for (const Shdr& s : sh) {
    if (s.sh_type != SHT_DYNSYM || s.sh_link >= sh.size()) continue;
    const Shdr& str = sh[s.sh_link];
    need(s.sh_offset, s.sh_size);
    need(str.sh_offset, str.sh_size);
    for (uint64_t k = 1; k < s.sh_size / sizeof(Sym); ++k) {
      Sym sym;
      std::memcpy(&sym, f.data() + s.sh_offset + k * sizeof(Sym), sizeof sym);
      unsigned bind = sym.st_info >> 4, vis = sym.st_other & 3;
      if (sym.st_shndx == SHN_UNDEF || (bind != STB_GLOBAL && bind != STB_WEAK && bind != STB_GNU_UNIQUE)) continue;
      if (vis == STV_HIDDEN || vis == STV_INTERNAL) continue;
      if (sym.st_name >= str.sh_size) throw Error(path + ": bad symbol name offset");
      const char* name = f.data() + str.sh_offset + sym.st_name;
      size_t len = strnlen(name, str.sh_size - sym.st_name);
      out.emplace_back(name, len);
    }
  }
  return out;
}
}  // namespace

std::vector<std::string> defined_dynamic_symbols(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot read " + path);
  std::vector<char> f((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (f.size() < EI_NIDENT || std::memcmp(f.data(), ELFMAG, SELFMAG) != 0) throw Error(path + " is not an ELF file");
  if (f[EI_CLASS] == ELFCLASS64) return elf_symbols<Elf64_Ehdr, Elf64_Shdr, Elf64_Sym>(f, path);
  return elf_symbols<Elf32_Ehdr, Elf32_Shdr, Elf32_Sym>(f, path);
}

}  // namespace hilorl::conformance
