#include "distributed/grad_sync.h"

#include <torch/torch.h>

#include <chrono>
#include <optional>

#include "core/error.h"
#include "distributed/group.h"

namespace craft::distributed {

struct GradientSync::State {
  struct Slot {
    torch::Tensor parameter;
    int64_t offset = 0;  ///< in its bucket's buffer
    int64_t numel = 0;
    bool ready = false;  ///< its gradient arrived this step
    unsigned hook = 0;
  };
  struct Bucket {
    std::vector<size_t> slots;
    /// [gradients + slots] flat, the parameters' dtype and device: the gradients, then a 1/0
    /// flag per slot (its gradient arrived), so that one all-reduce also says which
    /// parameters got a gradient on any rank.
    torch::Tensor buffer;
    int64_t gradients = 0;  ///< where the flags start
    int64_t ready = 0;
    std::optional<PendingReduce> pending;
  };
  DistributedGroup* group = nullptr;
  std::vector<Slot> slots;
  std::vector<Bucket> buckets;
  size_t next_launch = 0;

  void launch_ready() {
    while (next_launch < buckets.size() &&
           buckets[next_launch].ready == static_cast<int64_t>(buckets[next_launch].slots.size())) {
      launch(next_launch++);
    }
  }

  void launch(size_t b) {
    Bucket& bucket = buckets[b];
    std::vector<float> flags;
    for (size_t s : bucket.slots) {
      if (!slots[s].ready) bucket.buffer.narrow(0, slots[s].offset, slots[s].numel).zero_();
      flags.push_back(slots[s].ready ? 1.0f : 0.0f);
    }
    bucket.buffer.narrow(0, bucket.gradients, static_cast<int64_t>(flags.size()))
        .copy_(torch::tensor(flags));
    bucket.pending =
        group->allreduce_sum_async(bucket.buffer, "gradient bucket " + std::to_string(b));
  }

  void on_gradient(size_t s, const torch::Tensor& grad) {
    Slot& slot = slots[s];
    CRAFT_DEMAND(!slot.ready, "GradientSync: a gradient arrived twice in one backward");
    torch::NoGradGuard no_grad;
    // Scaled on the way in: the sum over the ranks is then the mean.
    torch::Tensor slice = buckets_of[s]->buffer.narrow(0, slot.offset, slot.numel);
    at::mul_out(slice, grad.reshape({-1}), 1.0 / static_cast<double>(group->world_size()));
    slot.ready = true;
    ++buckets_of[s]->ready;
    launch_ready();
  }

  std::vector<Bucket*> buckets_of;  ///< per slot
};

GradientSync::GradientSync(DistributedGroup& group, const std::vector<torch::Tensor>& parameters,
                           double bucket_mb)
    : state_(std::make_unique<State>()) {
  State& st = *state_;
  st.group = &group;
  for (const torch::Tensor& p : parameters) {
    if (p.requires_grad()) st.slots.push_back({p, 0, p.numel(), false, 0});
  }
  const auto bucket_bytes = static_cast<int64_t>(bucket_mb * 1024.0 * 1024.0);
  std::vector<size_t> bucket_of(st.slots.size());
  // Reverse order: backward reaches the last layers first.
  int64_t bytes = 0;
  for (size_t i = st.slots.size(); i-- > 0;) {
    const torch::Tensor& p = st.slots[i].parameter;
    const bool fits = !st.buckets.empty() &&
                      bytes + static_cast<int64_t>(p.nbytes()) <= bucket_bytes &&
                      st.buckets.back().buffer.scalar_type() == p.scalar_type() &&
                      st.buckets.back().buffer.device() == p.device();
    if (!fits) {
      st.buckets.emplace_back();
      st.buckets.back().buffer = torch::empty({0}, p.options());
      bytes = 0;
    }
    State::Bucket& bucket = st.buckets.back();
    st.slots[i].offset = bucket.buffer.numel();
    bucket.buffer = torch::empty({bucket.buffer.numel() + p.numel()}, p.options());
    bucket.slots.push_back(i);
    bytes += static_cast<int64_t>(p.nbytes());
    bucket_of[i] = st.buckets.size() - 1;
  }
  for (State::Bucket& bucket : st.buckets) {
    bucket.gradients = bucket.buffer.numel();
    bucket.buffer = torch::empty({bucket.gradients + static_cast<int64_t>(bucket.slots.size())},
                                 bucket.buffer.options());
  }
  st.buckets_of.resize(st.slots.size());
  for (size_t i = 0; i < st.slots.size(); ++i) {
    st.buckets_of[i] = &st.buckets[bucket_of[i]];
    State* raw = state_.get();
    st.slots[i].hook = st.slots[i].parameter.register_hook(
        [raw, i](const torch::Tensor& grad) { raw->on_gradient(i, grad); });
  }
}

GradientSync::~GradientSync() {
  for (State::Slot& slot : state_->slots) slot.parameter.remove_hook(slot.hook);
}

int64_t GradientSync::num_buckets() const {
  return static_cast<int64_t>(state_->buckets.size());
}

void GradientSync::begin() {
  for (State::Slot& slot : state_->slots) slot.parameter.mutable_grad() = torch::Tensor();
}

double GradientSync::finish() {
  State& st = *state_;
  if (st.slots.empty()) return 0.0;
  while (st.next_launch < st.buckets.size()) st.launch(st.next_launch++);
  const auto start = std::chrono::steady_clock::now();
  for (State::Bucket& bucket : st.buckets) bucket.pending->wait();
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  for (State::Bucket& bucket : st.buckets) {
    const int64_t n = static_cast<int64_t>(bucket.slots.size());
    const torch::Tensor anywhere =
        bucket.buffer.narrow(0, bucket.gradients, n).to(torch::kCPU, torch::kFloat);
    const float* got = anywhere.data_ptr<float>();
    for (int64_t j = 0; j < n; ++j) {
      State::Slot& slot = st.slots[bucket.slots[j]];
      // A view into the bucket, not a copy; begin() lets it go before the next backward. A
      // gradient on any rank gives every rank one (the others' share counted as zero), so
      // that the ranks' parameters cannot drift apart.
      if (got[j] > 0.5f) {
        slot.parameter.mutable_grad() =
            bucket.buffer.narrow(0, slot.offset, slot.numel).view_as(slot.parameter);
      }
      slot.ready = false;
    }
    bucket.ready = 0;
    bucket.pending.reset();
  }
  st.next_launch = 0;
  return waited_s;
}

}  // namespace craft::distributed
