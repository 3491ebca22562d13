#include "distributed/group.h"

#include <c10/util/Exception.h>

#include <torch/csrc/distributed/c10d/PrefixStore.hpp>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#ifdef CRAFT_WITH_NCCL
#include <torch/csrc/distributed/c10d/ProcessGroupNCCL.hpp>
#endif

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "core/error.h"

namespace craft::distributed {

namespace {

using Milliseconds = std::chrono::milliseconds;

// c10::Error's what() carries a C++ backtrace; a user needs its first line.
std::string reason(const std::exception& e) {
  const auto* c10_error = dynamic_cast<const c10::Error*>(&e);
  std::string text = c10_error != nullptr ? c10_error->what_without_backtrace() : e.what();
  const size_t newline = text.find('\n');
  if (newline != std::string::npos) text.resize(newline);
  return text;
}

std::string rank_name(const WorldSpec& world) {
  return "rank " + std::to_string(world.rank) + " of " + std::to_string(world.world_size);
}

std::vector<uint8_t> to_bytes(const std::string& s) {
  return {s.begin(), s.end()};
}

// FNV-1a, 64 bits, in hex: a stable digest (std::hash may differ between builds).
std::string digest(const std::string& value) {
  uint64_t h = 0xcbf29ce484222325ULL;
  for (const unsigned char c : value) h = (h ^ c) * 0x100000001b3ULL;
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

bool loopback(const std::string& addr) {
  return addr == "localhost" || addr.rfind("127.", 0) == 0 || addr == "::1";
}

// The transport Gloo binds: GLOO_SOCKET_IFNAME's interface when set (as in PyTorch), the
// loopback for a world on this machine, else the address this machine's hostname resolves to.
std::shared_ptr<::gloo::transport::Device> gloo_device(const WorldSpec& world) {
  if (const char* interface = std::getenv("GLOO_SOCKET_IFNAME")) {
    return c10d::ProcessGroupGloo::createDeviceForInterface(interface);
  }
  if (loopback(world.master_addr)) {
    return c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1");
  }
  return c10d::ProcessGroupGloo::createDefaultDevice();
}

}  // namespace

struct DistributedGroup::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroup> group;
};

struct PendingReduce::Impl {
  c10::intrusive_ptr<c10d::Work> work;
  std::string context;  ///< "rank 0 of 2: <what>"
  Milliseconds timeout;
};

PendingReduce::PendingReduce(std::shared_ptr<Impl> impl) : impl_(std::move(impl)) {}

void PendingReduce::wait() {
  try {
    impl_->work->wait(impl_->timeout);
  } catch (const std::exception& e) {
    throw Error(impl_->context + " failed: " + reason(e) +
                " (another rank died or stopped answering)");
  }
}

namespace {

c10::intrusive_ptr<c10d::Store> connect_store(const WorldSpec& world, Milliseconds timeout,
                                              double timeout_s) {
  c10d::TCPStoreOptions options;
  options.port = static_cast<uint16_t>(world.master_port);
  options.isServer = world.rank == 0 && world.serve_store;
  options.waitWorkers = false;
  options.timeout = timeout;
  const std::string where = world.master_addr + ":" + std::to_string(world.master_port);
  try {
    c10::intrusive_ptr<c10d::Store> store =
        c10::make_intrusive<c10d::TCPStore>(world.master_addr, options);
    if (world.store_prefix.empty()) return store;
    return c10::make_intrusive<c10d::PrefixStore>(world.store_prefix, store);
  } catch (const std::exception& e) {
    if (options.isServer) {
      throw Error(rank_name(world) + ": cannot serve the rendezvous at " + where + ": " +
                  reason(e) + " (another run on that port? set MASTER_PORT)");
    }
    throw Error(rank_name(world) + ": rank 0's rendezvous at " + where + " did not answer within " +
                std::to_string(timeout_s) + " s: " + reason(e) +
                " (is rank 0 running? check MASTER_ADDR and MASTER_PORT)");
  }
}

// Every rank announces itself; rank 0 names the ranks missing after the timeout, the others
// learn that rank 0 saw everyone.
void await_every_rank(c10d::Store& store, const WorldSpec& world, Milliseconds timeout,
                      double timeout_s) {
  store.set("craft/joined/" + std::to_string(world.rank), to_bytes("1"));
  if (world.rank != 0) {
    try {
      store.wait({"craft/all_joined"}, timeout);
    } catch (const std::exception& e) {
      throw Error(rank_name(world) + ": the rendezvous did not complete within " +
                  std::to_string(timeout_s) + " s (" + reason(e) + ")");
    }
    return;
  }
  std::vector<std::string> keys;
  for (int r = 1; r < world.world_size; ++r) keys.push_back("craft/joined/" + std::to_string(r));
  try {
    store.wait(keys, timeout);
  } catch (const std::exception&) {
    std::string missing;
    for (int r = 1; r < world.world_size; ++r) {
      if (!store.check({keys[r - 1]})) missing += (missing.empty() ? "" : ", ") + std::to_string(r);
    }
    throw Error(rank_name(world) + ": the rendezvous at " + world.master_addr + ":" +
                std::to_string(world.master_port) + " did not complete within " +
                std::to_string(timeout_s) + " s: rank(s) " + missing + " never joined");
  }
  store.set("craft/all_joined", to_bytes("1"));
}

}  // namespace

DistributedGroup::DistributedGroup(const WorldSpec& world, double timeout_s)
    : world_(world), timeout_s_(timeout_s), impl_(std::make_unique<Impl>()) {
  if (!(timeout_s > 0)) {
    throw Error("distributed timeout: expected > 0 s, found " + std::to_string(timeout_s));
  }
  const Milliseconds timeout(static_cast<int64_t>(timeout_s * 1000.0));
  impl_->store = connect_store(world, timeout, timeout_s);
  await_every_rank(*impl_->store, world, timeout, timeout_s);
}

std::string DistributedGroup::backend_for(const std::string& device) {
  return device.rfind("cuda", 0) == 0 ? "nccl" : "gloo";
}

std::string DistributedGroup::rank_device(const std::string& device) const {
  return device == "cuda" ? "cuda:" + std::to_string(world_.local_rank) : device;
}

void DistributedGroup::start_backend(const std::string& device) {
  if (impl_->group) return;
  const Milliseconds timeout(static_cast<int64_t>(timeout_s_ * 1000.0));
  const std::string backend = backend_for(device);
  try {
    if (backend == "nccl") {
#ifdef CRAFT_WITH_NCCL
      // Without these NCCL ignores the timeout, and a dead peer hangs the others: blocking
      // waits make Work::wait throw after it, so the error names the rank as with Gloo.
      ::setenv("NCCL_BLOCKING_WAIT", "1", 0);
      ::setenv("NCCL_ASYNC_ERROR_HANDLING", "1", 0);
      auto options = c10d::ProcessGroupNCCL::Options::create();
      options->timeout = timeout;
      impl_->group = c10::make_intrusive<c10d::ProcessGroupNCCL>(impl_->store, world_.rank,
                                                                 world_.world_size, options);
#else
      throw Error("device " + device +
                  ": NCCL needs a libtorch built with CUDA; this one has none");
#endif
    } else {
      auto options = c10d::ProcessGroupGloo::Options::create(timeout);
      options->devices.push_back(gloo_device(world_));
      impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, world_.rank,
                                                                 world_.world_size, options);
    }
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(rank_name(world_) + ": cannot create the " + backend +
                " process group: " + reason(e));
  }
  backend_ = backend;
  device_ = device;
}

// Rank 0 serves the store: it leaves last, once every rank said it is done, so that no rank
// loses the store in its last exchange. A failed run skips this (the error is on its way).
DistributedGroup::~DistributedGroup() {
  if (std::uncaught_exceptions() > 0) return;
  try {
    impl_->store->set("craft/done/" + std::to_string(world_.rank), to_bytes("1"));
    if (world_.rank != 0) return;
    std::vector<std::string> keys;
    for (int r = 1; r < world_.world_size; ++r) keys.push_back("craft/done/" + std::to_string(r));
    impl_->store->wait(keys, Milliseconds(static_cast<int64_t>(timeout_s_ * 1000.0)));
  } catch (const std::exception&) {
    // A rank that failed after us has reported it itself.
  }
}

std::string DistributedGroup::next_key(const std::string& what) {
  return "craft/" + std::to_string(sequence_++) + "/" + what;
}

void DistributedGroup::broadcast(const std::vector<torch::Tensor>& tensors,
                                 const std::string& what) {
  CRAFT_DEMAND(impl_->group, "DistributedGroup::broadcast before start_backend");
  try {
    for (const torch::Tensor& t : tensors) {
      std::vector<at::Tensor> one{t.detach()};
      impl_->group->broadcast(one)->wait(Milliseconds(static_cast<int64_t>(timeout_s_ * 1e3)));
    }
  } catch (const std::exception& e) {
    throw Error(rank_name(world_) + ": broadcast of " + what + " from rank 0 failed: " + reason(e) +
                " (another rank died or stopped answering)");
  }
}

PendingReduce DistributedGroup::allreduce_sum_async(const torch::Tensor& tensor,
                                                    const std::string& what) {
  CRAFT_DEMAND(impl_->group, "DistributedGroup::allreduce_sum_async before start_backend");
  auto impl = std::make_shared<PendingReduce::Impl>();
  impl->context = rank_name(world_) + ": all-reduce of " + what;
  impl->timeout = Milliseconds(static_cast<int64_t>(timeout_s_ * 1000.0));
  try {
    std::vector<at::Tensor> one{tensor};
    impl->work = impl_->group->allreduce(one);
  } catch (const std::exception& e) {
    throw Error(impl->context + " failed: " + reason(e));
  }
  return PendingReduce(std::move(impl));
}

std::vector<double> DistributedGroup::allreduce_sum(const std::vector<double>& values,
                                                    const std::string& what) {
  if (values.empty()) return {};
  torch::Tensor t = torch::tensor(values, torch::kFloat64).to(torch::Device(device_));
  allreduce_sum_async(t, what).wait();
  t = t.cpu();
  const double* data = t.data_ptr<double>();
  return {data, data + values.size()};
}

// The ranks say they have read `key`'s values; rank 0, which serves the store, waits for
// them. Else rank 0 could end (say, refusing the configs) while a rank still reads, which
// would see the store vanish instead of the reason.
void DistributedGroup::read_by_every_rank(const std::string& key) {
  if (world_.rank != 0) {
    impl_->store->set(key + "/read/" + std::to_string(world_.rank), to_bytes("1"));
    return;
  }
  std::vector<std::string> read;
  for (int r = 1; r < world_.world_size; ++r) read.push_back(key + "/read/" + std::to_string(r));
  impl_->store->wait(read, Milliseconds(static_cast<int64_t>(timeout_s_ * 1000.0)));
}

std::vector<std::string> DistributedGroup::all_gather_bytes(const std::string& value,
                                                            const std::string& what) {
  const std::string key = next_key(what);
  std::vector<std::string> values;
  try {
    impl_->store->set(key + "/" + std::to_string(world_.rank), to_bytes(value));
    for (int r = 0; r < world_.world_size; ++r) {
      const std::vector<uint8_t> bytes = impl_->store->get(key + "/" + std::to_string(r));
      values.emplace_back(bytes.begin(), bytes.end());
    }
    read_by_every_rank(key);
  } catch (const std::exception& e) {
    throw Error(rank_name(world_) + ": exchanging the " + what + " failed: " + reason(e) +
                " (another rank died or stopped answering)");
  }
  return values;
}

std::string DistributedGroup::broadcast_bytes(const std::string& value, const std::string& what) {
  const std::string key = next_key(what);
  try {
    if (world_.rank != 0) {
      const std::vector<uint8_t> bytes = impl_->store->get(key);
      read_by_every_rank(key);
      return {bytes.begin(), bytes.end()};
    }
    impl_->store->set(key, to_bytes(value));
    read_by_every_rank(key);
    // A checkpoint can be a gigabyte: out of the store's memory once everyone has it.
    impl_->store->deleteKey(key);
    return value;
  } catch (const std::exception& e) {
    throw Error(rank_name(world_) + ": sending rank 0's " + what + " failed: " + reason(e) +
                " (a rank died or stopped answering)");
  }
}

void DistributedGroup::require_same(const std::string& what, const std::string& value) {
  const std::vector<std::string> values = all_gather_bytes(digest(value), what + " hash");
  std::string differing;
  for (int r = 1; r < world_.world_size; ++r) {
    if (values[r] != values[0]) {
      differing +=
          (differing.empty() ? "rank " : ", rank ") + std::to_string(r) + " has hash " + values[r];
    }
  }
  if (!differing.empty()) {
    throw Error(rank_name(world_) + ": the ranks were started with different " + what +
                ": rank 0 has hash " + values[0] + ", " + differing +
                " (give every rank the same config, overrides and data)");
  }
}

}  // namespace craft::distributed
