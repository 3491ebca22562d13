#include "models/state_dict.h"

#include <caffe2/serialize/inline_container.h>
#include <torch/csrc/jit/serialization/import_read.h>
#include <torch/serialize.h>
#include <torch/torch.h>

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

/// torch::pickle_load(bytes), through BoundedReader.
torch::IValue pickle_load_bounded(const std::vector<char>& bytes) {
  caffe2::serialize::PyTorchStreamReader reader(std::make_shared<BoundedReader>(bytes));
  return torch::jit::readArchiveAndTensors("data", /*pickle_prefix=*/"", /*tensor_prefix=*/"",
                                           c10::nullopt, c10::nullopt, c10::nullopt, reader);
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
    out[entry.key().toStringRef()] = entry.value().toTensor();
  }
  return out;
}

}  // namespace craft::models
