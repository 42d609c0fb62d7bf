#pragma once
// The graph-cut session a front end keeps between the runs of its job (hv serve): when a
// cut step differs from the one before it only by its strokes, and nothing else has
// written the store since, ops.select.graphcut refines the kept graph instead of building
// it again (paper Fig. 6). A refinement labels exactly as a fresh cut does (ops/graphcut.h),
// so the store it writes is the one `hv run` of the same job writes.
//
// The kept session holds its graph (at most the cut's max_graph_bytes, half the run's
// --mem) and the z-buffers its strokes were painted on (an eighth); a front end clears
// it before any other work that needs that memory.

#include <memory>
#include <mutex>
#include <string>

namespace hv {

class GraphCutSession;
class StrokeZBuffer;

class CutSessions {
 public:
  CutSessions();
  ~CutSessions();
  CutSessions(const CutSessions&) = delete;
  CutSessions& operator=(const CutSessions&) = delete;

  void clear();  // drops the kept session

  // For ops.select.graphcut. `key` names every input of the cut but its strokes, with
  // the store's id and version: take hands over the session and the strokes' z-buffers
  // kept under that key (and keeps nothing); under another key it drops them and hands
  // over nulls.
  void take(const std::string& key, std::unique_ptr<GraphCutSession>* session,
            std::unique_ptr<StrokeZBuffer>* zbuffer);
  void keep(std::string key, std::unique_ptr<GraphCutSession> session,
            std::unique_ptr<StrokeZBuffer> zbuffer);

 private:
  std::mutex mu_;
  std::string key_;
  std::unique_ptr<GraphCutSession> session_;
  std::unique_ptr<StrokeZBuffer> zbuffer_;
};

}  // namespace hv
