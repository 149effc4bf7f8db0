#include "session_hooks.h"

#include <memory>
#include <utility>

#include "session_observer.h"

namespace ddrive::app {
namespace {

// Hears the sessions for the robot side: the software stop only (the run recorder records
// the runs).
class EstopListener final : public server::SessionObserver {
 public:
  explicit EstopListener(std::function<void(bool)> listener) : listener_(std::move(listener)) {}

  void on_run_ended(std::shared_ptr<const server::EndedRun> /*run*/) override {}
  void on_estop_changed(bool engaged) override { listener_(engaged); }

 private:
  std::function<void(bool)> listener_;
};

}  // namespace

void SessionManagerHooks::set_plant_factory(robot::SessionPlantFactory factory) {
  sessions_.set_plant_factory(std::move(factory));
}

void SessionManagerHooks::on_estop_changed(std::function<void(bool engaged)> listener) {
  sessions_.set_observer(std::make_shared<EstopListener>(std::move(listener)));
}

void SessionManagerHooks::publish_event(std::string_view event, const nlohmann::json& fields) {
  sessions_.publish_event(event, fields);
}

}  // namespace ddrive::app
