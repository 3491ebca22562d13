#pragma once
// Version and threading facts from the linked libtorch, without including torch here.

#include <string>

namespace craft {

std::string torch_version();  ///< "1.13.1"
int torch_num_threads();      ///< intra-op threads in force

}  // namespace craft
