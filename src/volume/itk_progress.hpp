#pragma once
// Forwards ITK ProgressEvents of a filter to a boodle::Progress. Internal (volume, preprocess).

#include <itkCommand.h>
#include <itkProcessObject.h>

#include "boodle/core/progress.hpp"

namespace boodle::volume::itk_bridge {

class ProgressObserver : public itk::Command {
 public:
  using Self = ProgressObserver;
  using Superclass = itk::Command;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self);

  Progress* sink = nullptr;

  void Execute(itk::Object* caller, const itk::EventObject& event) override {
    Execute(static_cast<const itk::Object*>(caller), event);
  }
  void Execute(const itk::Object* caller, const itk::EventObject& event) override {
    if (sink != nullptr && itk::ProgressEvent().CheckEvent(&event)) {
      sink->update(static_cast<const itk::ProcessObject*>(caller)->GetProgress());
    }
  }

 protected:
  ProgressObserver() = default;
};

/// Attaches a progress observer to a filter (no-op for a null sink).
inline void observe(itk::ProcessObject* filter, Progress* sink) {
  if (sink == nullptr) return;
  auto o = ProgressObserver::New();
  o->sink = sink;
  filter->AddObserver(itk::ProgressEvent(), o);
}

}  // namespace boodle::volume::itk_bridge
