// The graph-cut session a front end keeps between runs (jobs/operators/support/cut_sessions.h).
#include "jobs/operators/support/cut_sessions.h"

#include "jobs/operators/support/screen_strokes.h"
#include "ops/graphcut.h"

namespace hv {

CutSessions::CutSessions() = default;
CutSessions::~CutSessions() = default;

void CutSessions::clear() {
  std::unique_ptr<GraphCutSession> session;  // freed outside the lock
  std::unique_ptr<StrokeZBuffer> zbuffer;
  take("", &session, &zbuffer);
}

void CutSessions::take(const std::string& key, std::unique_ptr<GraphCutSession>* session,
                       std::unique_ptr<StrokeZBuffer>* zbuffer) {
  std::unique_ptr<GraphCutSession> s;
  std::unique_ptr<StrokeZBuffer> z;
  bool same = false;
  {
    std::lock_guard<std::mutex> lock(mu_);
    s = std::move(session_);
    z = std::move(zbuffer_);
    same = !key.empty() && key_ == key;
    key_.clear();
  }
  if (same) {
    *session = std::move(s);
    *zbuffer = std::move(z);
  } else {
    session->reset();
    zbuffer->reset();
  }  // what was kept under another key is freed here
}

void CutSessions::keep(std::string key, std::unique_ptr<GraphCutSession> session,
                       std::unique_ptr<StrokeZBuffer> zbuffer) {
  std::lock_guard<std::mutex> lock(mu_);
  key_ = std::move(key);
  session_ = std::move(session);
  zbuffer_ = std::move(zbuffer);
}

}  // namespace hv
