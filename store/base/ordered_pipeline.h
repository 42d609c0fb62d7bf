#pragma once
// hv's one ordered parallel pipeline (ingest's frames, an edit's tiles, a job's units):
// items are made in order, worked on in parallel with at most `tokens` in flight, and
// finished serially in the order they were made. The first error, from a work or a finish,
// stops the source; items already in flight are not finished. No exception leaves it: a
// std::bad_alloc becomes Status::out_of_memory, any other std::exception an I/O error,
// each with the item's label.

#include <tbb/parallel_pipeline.h>
#include <tbb/task_arena.h>

#include <atomic>
#include <cstddef>
#include <exception>
#include <functional>
#include <new>
#include <string>

#include "store/base/status.h"

namespace hv {

template <class Item>
struct OrderedPipeline {
  size_t tokens = 1;
  int threads = 0;                      // a task arena of this many; 0: the caller's arena
  std::function<Item(size_t)> make;     // serial, in order
  std::function<Status(Item&)> work;    // parallel
  std::function<Status(Item&)> finish;  // serial, in order; only after a work that succeeded
  std::function<std::string(const Item&)> label;  // names an item in an exception's message
};

template <class Item>
Status run_ordered(size_t count, const OrderedPipeline<Item>& p) {
  std::atomic<bool> failed{false};
  Status first_error;
  size_t next = 0;
  struct Slot {
    Item item;
    Status status;
  };
  auto guarded = [&](const std::function<Status(Item&)>& f, Item& item) -> Status {
    try {
      return f(item);
    } catch (const std::bad_alloc&) {
      return Status::out_of_memory(p.label ? p.label(item) : std::string("work"));
    } catch (const std::exception& e) {
      return Status::io_error((p.label ? p.label(item) : std::string("work")) + ": " + e.what());
    }
  };
  auto body = [&] {
    tbb::parallel_pipeline(
        p.tokens,
        tbb::make_filter<void, Slot*>(tbb::filter_mode::serial_in_order,
                                      [&](tbb::flow_control& fc) -> Slot* {
                                        if (next >= count || failed.load()) {
                                          fc.stop();
                                          return nullptr;
                                        }
                                        return new Slot{p.make(next++), Status()};
                                      }) &
            tbb::make_filter<Slot*, Slot*>(tbb::filter_mode::parallel,
                                           [&](Slot* s) {
                                             if (!failed.load())
                                               s->status = guarded(p.work, s->item);
                                             return s;
                                           }) &
            tbb::make_filter<Slot*, void>(tbb::filter_mode::serial_in_order, [&](Slot* s) {
              if (!failed.load()) {
                Status st = s->status.is_ok() ? guarded(p.finish, s->item) : s->status;
                if (!st.is_ok()) {
                  first_error = st;
                  failed.store(true);
                }
              }
              delete s;
            }));
  };
  if (p.threads > 0) {
    tbb::task_arena arena(p.threads);
    arena.execute(body);
  } else {
    body();
  }
  return failed.load() ? first_error : Status::ok();
}

}  // namespace hv
