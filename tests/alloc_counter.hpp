/// @file alloc_counter.hpp
/// @brief Allocation counting for zero-allocation tests.
///
/// tests/alloc_counter.cpp replaces the global operator new/delete of the
/// whole test binary. The replacements only forward to malloc/free and count
/// when the current thread has opted in with a CountAllocations object, so
/// every other test (and every other thread) is unaffected.
#pragma once

#include <cstddef>

namespace imucal::test {
namespace detail {
extern thread_local bool g_count_allocations;
extern thread_local std::size_t g_allocations;
}  // namespace detail

/// RAII opt-in of the allocation counter for the current thread: counts every
/// operator new between construction and destruction.
struct CountAllocations {
  CountAllocations() {
    detail::g_allocations = 0;
    detail::g_count_allocations = true;
  }
  ~CountAllocations() { detail::g_count_allocations = false; }
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  /// Allocations so far.
  std::size_t count() const { return detail::g_allocations; }
};
}  // namespace imucal::test
