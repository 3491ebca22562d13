#include "models/state_dict.h"

#include <caffe2/serialize/inline_container.h>
#include <torch/csrc/jit/serialization/import_read.h>
#include <torch/serialize.h>
#include <torch/torch.h>

#include <algorithm>
#include <cstring>
#include <fstream>
#include <iterator>
#include <set>
#include <sstream>

#include "core/error.h"
#include "core/fs.h"

namespace craft::models {
namespace {

std::string shape_of(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.sizes();
  return s.str();
}

std::string shape_of_strides(const torch::Tensor& t) {
  std::ostringstream s;
  s << t.strides();
  return s.str();
}

bool has_prefix(const std::string& name, const std::vector<std::string>& prefixes) {
  for (const auto& p : prefixes) {
    if (name.compare(0, p.size(), p) == 0) return true;
  }
  return false;
}

/// What torch::pickle_load reads through, with a bounds check that holds. libtorch 1.13's own
/// reader checks pos + n <= size, which wraps for the offsets a corrupt zip directory gives
/// (pos near 2^64), and then reads before its buffer (found by fuzz_bundle). A short read
/// here makes the zip reader refuse the archive instead.
class BoundedReader : public caffe2::serialize::ReadAdapterInterface {
 public:
  explicit BoundedReader(const std::vector<char>& bytes) : bytes_(bytes) {}
  size_t size() const override { return bytes_.size(); }
  size_t read(uint64_t pos, void* buf, size_t n, const char* /*what*/) const override {
    if (pos > bytes_.size() || n > bytes_.size() - pos) return 0;
    std::memcpy(buf, bytes_.data() + pos, n);
    return n;
  }

 private:
  const std::vector<char>& bytes_;
};

uint64_t le(const std::vector<char>& b, size_t at, int n) {
  uint64_t v = 0;
  for (int i = n - 1; i >= 0; --i) v = (v << 8) | static_cast<uint8_t>(b[at + i]);
  return v;
}

/// Whether the pickle in b[begin, end) declares no string, bytes or integer longer than what
/// follows it: libtorch's unpickler allocates (and zeroes) the declared length first, up to
/// 2^64, before it finds the data short (found by fuzz_bundle). Stops at STOP or at an opcode
/// it does not know, which the unpickler itself refuses.
bool pickle_lengths_fit(const std::vector<char>& b, size_t begin, size_t end) {
  size_t at = begin;
  while (at < end) {
    const auto op = static_cast<uint8_t>(b[at++]);
    const size_t left = end - at;
    // The width of the length prefix of a counted opcode, or of a fixed argument.
    int counted = 0, fixed = 0;
    switch (op) {
      case 'X':
      case 'B':
      case 'T':
      case 0x8b:
        counted = 4;
        break;  // BINUNICODE .. LONG4
      case 'U':
      case 'C':
      case 0x8a:
      case 0x8c:
        counted = 1;
        break;  // SHORT_* and LONG1
      case 0x8d:
      case 0x8e:
        counted = 8;
        break;  // BINUNICODE8, BINBYTES8
      case 0x80:
      case 'K':
      case 'q':
      case 'h':
        fixed = 1;
        break;
      case 'M':
        fixed = 2;
        break;
      case 'J':
      case 'r':
      case 'j':
        fixed = 4;
        break;
      case 'G':
      case 0x95:
        fixed = 8;
        break;     // BINFLOAT, FRAME
      case 'c': {  // GLOBAL: module and name, each a line
        for (int line = 0; line < 2; ++line) {
          while (at < end && b[at] != '\n') ++at;
          if (at++ >= end) return false;
        }
        break;
      }
      case '.':
        return true;
      case '(':
      case ')':
      case 't':
      case 0x85:
      case 0x86:
      case 0x87:
      case ']':
      case 'e':
      case 'a':
      case 'l':
      case '}':
      case 's':
      case 'u':
      case 'R':
      case 'b':
      case 0x81:
      case 'Q':
      case 'N':
      case 0x88:
      case 0x89:
      case 0x94:
        break;
      default:
        return true;
    }
    if (static_cast<size_t>(counted + fixed) > left) return false;
    const uint64_t length = counted ? le(b, at, counted) : 0;
    if (length > left - static_cast<size_t>(counted)) return false;
    at += static_cast<size_t>(counted + fixed) + length;
  }
  return true;
}

/// Refuses an archive whose zip directory declares an entry larger than the file, or a
/// compressed one (torch writes its entries stored), or whose data.pkl declares lengths past
/// its end: libtorch allocates a declared size before it checks it against the data.
void check_archive(const std::vector<char>& b, const std::string& path) {
  const auto refuse = [&](const std::string& what) {
    throw Error(path + ": expected a pickled dict of named tensors, found " + what);
  };
  if (b.size() < 22) refuse("no zip archive (too short)");
  size_t eocd = b.size() - 22;
  while (eocd > 0 && le(b, eocd, 4) != 0x06054b50) --eocd;
  if (le(b, eocd, 4) != 0x06054b50) refuse("no zip directory");
  const uint64_t entries = le(b, eocd + 10, 2), dir_size = le(b, eocd + 12, 4);
  uint64_t at = le(b, eocd + 16, 4);
  if (at == 0xffffffff || entries == 0xffff) return;  // zip64: libtorch's own checks hold there
  if (at > eocd || dir_size > eocd - at) refuse("a zip directory outside the file");
  for (uint64_t i = 0; i < entries; ++i) {
    if (at + 46 > eocd || le(b, at, 4) != 0x02014b50) refuse("a corrupt zip directory");
    const uint64_t size = le(b, at + 24, 4), name_size = le(b, at + 28, 2);
    const uint64_t header = le(b, at + 42, 4);
    if (le(b, at + 10, 2) != 0 || le(b, at + 20, 4) != size || size > b.size()) {
      refuse("a zip entry that is compressed or larger than the file");
    }
    const std::string name(b.data() + std::min<uint64_t>(at + 46, eocd),
                           std::min<uint64_t>(name_size, eocd - std::min<uint64_t>(at + 46, eocd)));
    if (name.size() >= 8 && name.compare(name.size() - 8, 8, "data.pkl") == 0) {
      if (header + 30 > b.size()) refuse("a zip entry outside the file");
      const uint64_t data = header + 30 + le(b, header + 26, 2) + le(b, header + 28, 2);
      if (data > b.size() || size > b.size() - data || !pickle_lengths_fit(b, data, data + size)) {
        refuse("a pickle that declares more data than it holds");
      }
    }
    at += 46 + name_size + le(b, at + 30, 2) + le(b, at + 32, 2);
  }
}

/// torch::pickle_load(bytes), through BoundedReader.
torch::IValue pickle_load_bounded(const std::vector<char>& bytes) {
  caffe2::serialize::PyTorchStreamReader reader(std::make_shared<BoundedReader>(bytes));
  return torch::jit::readArchiveAndTensors("data", /*pickle_prefix=*/"", /*tensor_prefix=*/"",
                                           c10::nullopt, c10::nullopt, c10::nullopt, reader);
}

/// Why `t` reads outside its storage, or "" when it does not: a corrupt pickle can declare
/// sizes, strides or an offset past the storage record it names (or a storage of no bytes),
/// and libtorch 1.13's unpickler builds that tensor unchecked; a copy from it then reads
/// outside the buffer or through a null pointer (found by fuzz_bundle).
std::string outside_storage(const torch::Tensor& t) {
  if (t.layout() != torch::kStrided || t.is_quantized()) return "a tensor that is not dense";
  if (t.numel() == 0) return "";
  if (t.storage_offset() < 0) return "a negative storage offset";
  int64_t last = t.storage_offset();  // the furthest element the tensor reaches
  for (int64_t d = 0; d < t.dim(); ++d) {
    int64_t reach = 0;
    if (t.stride(d) < 0 || __builtin_mul_overflow(t.size(d) - 1, t.stride(d), &reach) ||
        __builtin_add_overflow(last, reach, &last)) {
      return "strides " + shape_of_strides(t) + " that reach past any storage";
    }
  }
  const auto item = static_cast<int64_t>(t.element_size());
  int64_t bytes = 0;
  if (__builtin_mul_overflow(last + 1, item, &bytes) ||
      bytes > static_cast<int64_t>(t.storage().nbytes()) || t.storage().data() == nullptr) {
    return "shape " + shape_of(t) + " at offset " + std::to_string(t.storage_offset()) +
           " past its storage of " + std::to_string(t.storage().nbytes()) + " bytes";
  }
  return "";
}

}  // namespace

NamedTensors module_state(const torch::nn::Module& module) {
  NamedTensors out;
  for (const auto& item : module.named_parameters(/*recurse=*/true)) {
    out[item.key()] = item.value().detach().to(torch::kCPU);
  }
  for (const auto& item : module.named_buffers(/*recurse=*/true)) {
    out[item.key()] = item.value().detach().to(torch::kCPU);
  }
  return out;
}

void load_module_state(torch::nn::Module& module, const NamedTensors& tensors,
                       const std::string& source, const std::vector<std::string>& ignore_prefixes) {
  torch::NoGradGuard no_grad;
  std::set<std::string> used;
  auto copy_into = [&](const std::string& name, torch::Tensor& target) {
    const auto it = tensors.find(name);
    if (it == tensors.end()) {
      throw Error(source + ": " + name + ": expected a tensor of shape " + shape_of(target) +
                  ", found none");
    }
    if (!it->second.sizes().equals(target.sizes())) {
      throw Error(source + ": " + name + ": expected shape " + shape_of(target) + ", found " +
                  shape_of(it->second));
    }
    target.copy_(it->second.to(target.device(), target.scalar_type()));
    used.insert(name);
  };
  for (auto& item : module.named_parameters(true)) copy_into(item.key(), item.value());
  for (auto& item : module.named_buffers(true)) copy_into(item.key(), item.value());
  for (const auto& [name, tensor] : tensors) {
    if (!used.count(name) && !has_prefix(name, ignore_prefixes)) {
      throw Error(source + ": " + name + ": expected no such entry (the model has none), found " +
                  "a tensor of shape " + shape_of(tensor));
    }
  }
}

void save_named_tensors(const std::string& path, const NamedTensors& tensors) {
  c10::Dict<std::string, torch::Tensor> dict;
  for (const auto& [name, tensor] : tensors) dict.insert(name, tensor.detach().to(torch::kCPU));
  const std::vector<char> bytes = torch::pickle_save(dict);
  write_file_atomic(path, std::string(bytes.begin(), bytes.end()));
}

NamedTensors load_named_tensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(path + ": expected a named-tensor file, found no readable file");
  const std::vector<char> bytes((std::istreambuf_iterator<char>(in)),
                                std::istreambuf_iterator<char>());
  torch::IValue value;
  try {
    check_archive(bytes, path);
    value = pickle_load_bounded(bytes);
  } catch (const c10::Error& e) {
    throw Error(path + ": expected a pickled dict of named tensors, found unreadable data (" +
                std::string(e.what_without_backtrace()) + ")");
  }
  if (!value.isGenericDict()) {
    throw Error(path + ": expected a dict of named tensors, found " + value.tagKind());
  }
  NamedTensors out;
  for (const auto& entry : value.toGenericDict()) {
    if (!entry.key().isString() || !entry.value().isTensor()) {
      throw Error(path + ": expected str -> tensor entries, found " + entry.key().tagKind() +
                  " -> " + entry.value().tagKind());
    }
    const std::string& name = entry.key().toStringRef();
    const std::string outside = outside_storage(entry.value().toTensor());
    if (!outside.empty()) {
      throw Error(path + ": " + name + ": expected a tensor within its storage, found " + outside);
    }
    out[name] = entry.value().toTensor();
  }
  return out;
}

std::map<std::string, std::vector<int64_t>> tensor_shapes(const NamedTensors& tensors) {
  std::map<std::string, std::vector<int64_t>> shapes;
  for (const auto& [name, tensor] : tensors) shapes[name] = tensor.sizes().vec();
  return shapes;
}

}  // namespace craft::models
