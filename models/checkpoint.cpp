#include "models/checkpoint.h"

#include <torch/torch.h>
#include <zip.h>

#include <memory>

#include "core/fs.h"
#include "core/ndarray.h"

namespace craft::models {

namespace {

using ShapeMap = std::map<std::string, std::vector<int64_t>>;

ShapeMap state_shapes(const torch::nn::Module& module) {
  ShapeMap shapes;
  for (const auto& p : module.named_parameters()) shapes[p.key()] = p.value().sizes().vec();
  for (const auto& b : module.named_buffers()) shapes[b.key()] = b.value().sizes().vec();
  return shapes;
}

// torch::load accepts a tensor of another shape without a word, so compare after loading.
void check_shapes(const ShapeMap& before, const torch::nn::Module& module,
                  const std::string& path) {
  for (const auto& [name, shape] : state_shapes(module)) {
    const auto it = before.find(name);
    if (it != before.end() && it->second != shape) {
      throw Error(path + ": tensor '" + name + "': expected shape " + shape_string(it->second) +
                  " (from the config), found " + shape_string(shape) +
                  " (the checkpoint was trained with another model config)");
    }
  }
}

std::string zip_code_message(int code) {
  zip_error_t error;
  zip_error_init_with_code(&error, code);
  std::string message = zip_error_strerror(&error);
  zip_error_fini(&error);
  return message;
}

// libtorch's zip reader skips the entries' CRC-32s, so a checkpoint damaged after it was
// written (a bad copy, a failing disk) would load wrong weights without a word.
void verify_checkpoint_entries(const std::string& path) {
  const std::string refused = path + ": expected a CRAFT checkpoint, found a corrupted file (";
  const std::string advice = "); use the run's other checkpoint (last.pt or best.pt) or retrain";
  int code = 0;
  std::unique_ptr<zip_t, decltype(&zip_discard)> zip(
      zip_open(path.c_str(), ZIP_RDONLY | ZIP_CHECKCONS, &code), &zip_discard);
  if (!zip) throw Error(refused + "the archive: " + zip_code_message(code) + advice);
  std::vector<char> buffer(1 << 16);
  const zip_int64_t entries = zip_get_num_entries(zip.get(), 0);
  for (zip_int64_t i = 0; i < entries; ++i) {
    const char* name = zip_get_name(zip.get(), static_cast<zip_uint64_t>(i), 0);
    const std::string entry = "entry '" + std::string(name ? name : "?") + "': ";
    zip_file_t* file = zip_fopen_index(zip.get(), static_cast<zip_uint64_t>(i), 0);
    if (file == nullptr) throw Error(refused + entry + zip_strerror(zip.get()) + advice);
    zip_int64_t read = 0;
    do {
      read = zip_fread(file, buffer.data(), buffer.size());
    } while (read > 0);
    const std::string problem = read < 0 ? zip_file_strerror(file) : "";
    zip_fclose(file);
    if (read < 0) throw Error(refused + entry + problem + advice);
  }
}

}  // namespace

torch::serialize::InputArchive open_checkpoint(const std::string& path,
                                               const torch::Device& device) {
  if (!path_exists(path)) throw Error(path + ": checkpoint not found");
  verify_checkpoint_entries(path);
  torch::serialize::InputArchive archive;
  try {
    archive.load_from(path, device);
  } catch (const c10::Error& e) {
    throw Error(path + ": expected a CRAFT checkpoint, found an unreadable file (" +
                std::string(e.what_without_backtrace()) + ")");
  }
  return archive;
}

void load_model_part(torch::serialize::InputArchive& archive, torch::nn::Module& module,
                     const std::string& path) {
  const ShapeMap before = state_shapes(module);
  torch::serialize::InputArchive model_archive;
  try {
    archive.read("model", model_archive);
    module.load(model_archive);
  } catch (const c10::Error& e) {
    throw Error(path + ": model tensors do not match the config (" +
                std::string(e.what_without_backtrace()) + ")");
  }
  check_shapes(before, module, path);
}

namespace {

// A checkpoint loads onto the device the module already lives on.
torch::serialize::InputArchive open_checkpoint_for(const torch::nn::Module& module,
                                                   const std::string& path) {
  torch::Device device(torch::kCPU);
  const auto parameters = module.parameters();
  if (!parameters.empty()) device = parameters.front().device();
  return open_checkpoint(path, device);
}

int64_t checkpoint_step(torch::serialize::InputArchive& archive) {
  c10::IValue meta;
  archive.read("meta", meta);
  return Json::parse(meta.toStringRef()).at("step").get<int64_t>();
}

}  // namespace

int64_t load_checkpoint_weights(torch::nn::Module& module, const std::string& path) {
  auto archive = open_checkpoint_for(module, path);
  load_model_part(archive, module, path);
  return checkpoint_step(archive);
}

namespace {

// Module::save nests one archive per submodule, so a dotted name is a path through them.
void collect_archive_tensors(torch::serialize::InputArchive& archive, const std::string& prefix,
                             std::map<std::string, torch::Tensor>& out) {
  for (const std::string& key : archive.keys()) {
    torch::serialize::InputArchive child;
    if (archive.try_read(key, child)) {
      collect_archive_tensors(child, prefix + key + ".", out);
      continue;
    }
    torch::Tensor tensor;
    if (archive.try_read(key, tensor)) out[prefix + key] = tensor;
  }
}

// A token table that gained rows at its end (ACT's additional_pos_embed when the affordance
// token is appended) keeps the positions it learned for the tokens it had.
bool grows_along_rows(const torch::Tensor& stored, const torch::Tensor& target) {
  if (stored.dim() != target.dim() || stored.dim() == 0) return false;
  if (stored.size(0) >= target.size(0)) return false;
  for (int64_t d = 1; d < stored.dim(); ++d) {
    if (stored.size(d) != target.size(d)) return false;
  }
  return true;
}

}  // namespace

PartialLoadReport load_matching_checkpoint_weights(torch::nn::Module& module,
                                                   const std::string& path) {
  auto archive = open_checkpoint_for(module, path);
  torch::serialize::InputArchive model_archive;
  std::map<std::string, torch::Tensor> stored;
  try {
    archive.read("model", model_archive);
    collect_archive_tensors(model_archive, "", stored);
  } catch (const c10::Error& e) {
    throw Error(path + ": expected a model part in the checkpoint, found none readable (" +
                std::string(e.what_without_backtrace()) + ")");
  }
  PartialLoadReport report;
  std::map<std::string, torch::Tensor> targets;
  for (const auto& p : module.named_parameters()) targets[p.key()] = p.value();
  for (const auto& b : module.named_buffers()) targets[b.key()] = b.value();
  torch::NoGradGuard no_grad;
  for (auto& [name, target] : targets) {
    const auto it = stored.find(name);
    if (it != stored.end() && it->second.sizes() == target.sizes()) {
      target.copy_(it->second);
      report.loaded.push_back(name);
    } else if (it != stored.end() && grows_along_rows(it->second, target)) {
      target.narrow(0, 0, it->second.size(0)).copy_(it->second);
      report.grown.push_back(name);
    } else {
      report.fresh.push_back(name);
    }
  }
  for (const auto& [name, tensor] : stored) {
    if (targets.count(name) == 0) report.unused.push_back(name);
  }
  report.step = checkpoint_step(archive);
  return report;
}

int64_t count_parameters(const torch::nn::Module& module) {
  int64_t count = 0;
  for (const auto& p : module.parameters()) {
    if (p.requires_grad()) count += p.numel();
  }
  return count;
}

ParameterReport parameter_report(const torch::nn::Module& module) {
  ParameterReport report;
  for (const auto& child : module.named_children()) {
    report.modules[child.key()] = count_parameters(*child.value());
  }
  int64_t own = 0;
  for (const auto& p : module.named_parameters(/*recurse=*/false)) {
    if (p.value().requires_grad()) own += p.value().numel();
  }
  if (own > 0) report.modules["(own)"] = own;
  report.num_params = count_parameters(module);
  return report;
}

}  // namespace craft::models
