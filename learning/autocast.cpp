#include "learning/autocast.h"

#include <ATen/autocast_mode.h>

namespace dt::mile {

AutocastScope::AutocastScope(const std::string& precision) : on_(precision == "bf16") {
  if (!on_) return;
  was_enabled_ = at::autocast::is_cpu_enabled();
  was_dtype_ = at::autocast::get_autocast_cpu_dtype();
  at::autocast::set_cpu_enabled(true);
  at::autocast::set_autocast_cpu_dtype(at::kBFloat16);
  at::autocast::increment_nesting();
}

AutocastScope::~AutocastScope() {
  if (!on_) return;
  // The bf16 copies of the weights are cached for the scope: drop them when
  // the outermost scope closes (the optimiser changes the weights next).
  if (at::autocast::decrement_nesting() == 0) at::autocast::clear_cache();
  at::autocast::set_cpu_enabled(was_enabled_);
  at::autocast::set_autocast_cpu_dtype(was_dtype_);
}

}  // namespace dt::mile
