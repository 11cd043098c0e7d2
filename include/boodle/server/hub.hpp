#pragma once
/// The broadcast point between what runs (simulations, GA runs, imports) and the WebSocket
/// clients of `/api/v1/stream`. Producers publish binary frames and JSON events; each subscriber
/// (one per socket) pulls them one message at a time, so a socket has at most one write in
/// flight. Frames are latest-wins per subscriber: a slow client skips frames and never stalls the
/// simulation. Events (progress, status changes) are queued in order, bounded per subscriber.

#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace boodle::server {

/// One message for a WebSocket client.
struct HubMessage {
  bool binary = false;                       ///< a frame (binary) or an event (JSON text)
  std::shared_ptr<const std::string> data;   ///< shared by every subscriber; never null
};

/// One client's view of the hub. Thread-safe. Obtained from Hub::subscribe; unsubscribes when
/// destroyed.
class Subscriber {
 public:
  /// The next message: queued events first, in order, then the latest frame; none when empty.
  [[nodiscard]] std::optional<HubMessage> next();
  /// Frames replaced by a newer one before this subscriber took them.
  [[nodiscard]] std::uint64_t frames_dropped() const;
  /// Events dropped because the queue was full (the oldest go first).
  [[nodiscard]] std::uint64_t events_dropped() const;

  Subscriber(const Subscriber&) = delete;
  Subscriber& operator=(const Subscriber&) = delete;
  ~Subscriber();

 private:
  friend class Hub;
  class Hub* hub_ = nullptr;
  std::function<void()> notify_;
  mutable std::mutex mutex_;
  std::deque<std::shared_ptr<const std::string>> events_;
  std::shared_ptr<const std::string> frame_;
  std::uint64_t frames_dropped_ = 0, events_dropped_ = 0;
  explicit Subscriber(Hub* hub, std::function<void()> notify);
  /// Queues and returns whether the subscriber had nothing pending before (then notify).
  bool push(bool binary, std::shared_ptr<const std::string> data);
};

/// Fans messages out to its subscribers. Thread-safe; must outlive its subscribers.
class Hub {
 public:
  /// Events kept per subscriber before the oldest are dropped.
  static constexpr std::size_t kMaxQueuedEvents = 1024;

  /// A new subscriber; `notify` is called (from the publishing thread, with the hub's lock held)
  /// when a message becomes available after the subscriber had none pending. It must not block
  /// or call into the hub: a WebSocket session posts a write to its own executor.
  [[nodiscard]] std::shared_ptr<Subscriber> subscribe(std::function<void()> notify);
  /// Publishes a binary frame: replaces any frame a subscriber has not taken yet.
  void publish_frame(std::shared_ptr<const std::string> frame);
  /// Publishes a JSON event (text) to every subscriber's queue.
  void publish_event(std::string json);
  /// Subscribers now.
  [[nodiscard]] std::size_t subscribers() const;

 private:
  friend class Subscriber;
  void remove(Subscriber* subscriber);
  void publish(bool binary, std::shared_ptr<const std::string> data);
  mutable std::mutex mutex_;
  std::vector<Subscriber*> subscribers_;
};

}  // namespace boodle::server
