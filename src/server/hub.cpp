#include "boodle/server/hub.hpp"

#include <algorithm>
#include <utility>

namespace boodle::server {

Subscriber::Subscriber(Hub* hub, std::function<void()> notify)
    : hub_(hub), notify_(std::move(notify)) {}

Subscriber::~Subscriber() {
  if (hub_ != nullptr) hub_->remove(this);
}

bool Subscriber::push(bool binary, std::shared_ptr<const std::string> data) {
  std::lock_guard lock(mutex_);
  const bool was_empty = events_.empty() && !frame_;
  if (binary) {
    if (frame_) ++frames_dropped_;
    frame_ = std::move(data);
  } else {
    if (events_.size() >= Hub::kMaxQueuedEvents) {
      events_.pop_front();
      ++events_dropped_;
    }
    events_.push_back(std::move(data));
  }
  return was_empty;
}

std::optional<HubMessage> Subscriber::next() {
  std::lock_guard lock(mutex_);
  if (!events_.empty()) {
    HubMessage m{false, std::move(events_.front())};
    events_.pop_front();
    return m;
  }
  if (frame_) return HubMessage{true, std::exchange(frame_, nullptr)};
  return std::nullopt;
}

std::uint64_t Subscriber::frames_dropped() const {
  std::lock_guard lock(mutex_);
  return frames_dropped_;
}

std::uint64_t Subscriber::events_dropped() const {
  std::lock_guard lock(mutex_);
  return events_dropped_;
}

std::shared_ptr<Subscriber> Hub::subscribe(std::function<void()> notify) {
  std::shared_ptr<Subscriber> s(new Subscriber(this, std::move(notify)));
  std::lock_guard lock(mutex_);
  subscribers_.push_back(s.get());
  return s;
}

void Hub::remove(Subscriber* subscriber) {
  std::lock_guard lock(mutex_);
  std::erase(subscribers_, subscriber);
}

void Hub::publish(bool binary, std::shared_ptr<const std::string> data) {
  // Notify under the hub's lock so a subscriber cannot be destroyed between push and notify;
  // notify only posts work (it must not block or call back into the hub).
  std::lock_guard lock(mutex_);
  for (Subscriber* s : subscribers_)
    if (s->push(binary, data) && s->notify_) s->notify_();
}

void Hub::publish_frame(std::shared_ptr<const std::string> frame) { publish(true, std::move(frame)); }

void Hub::publish_event(std::string json) {
  publish(false, std::make_shared<const std::string>(std::move(json)));
}

std::size_t Hub::subscribers() const {
  std::lock_guard lock(mutex_);
  return subscribers_.size();
}

}  // namespace boodle::server
