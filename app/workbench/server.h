// The workbench's HTTP server (Debian's cpp-httplib 0.11, plain HTTP: that version has no
// WebSocket). Every request must carry the token (`?token=...`), else 403. Routes:
//   GET  /                 the page (page.html, embedded at build time)
//   GET  /frame?after=S    the newest JPEG frame with a sequence number > S, waiting up to 10 s
//                          (headers X-Frame-Seq, X-Input-Seq, X-Effect-Seq, X-Draw-Ms, X-Encode-Ms)
//   GET  /state?after=V    the published state (JSON) once its version is > V, waiting up to 2 s
//   POST /input            a JSON array of input events for ImGui -> {"input_seq": N}
//   POST /command          one console command line (the page's command box) -> {"queued": true}
#pragma once

#include "hub.h"

#include <memory>
#include <string>

namespace gs::workbench {

class HttpServer {
public:
    HttpServer(Hub& hub, std::string token);
    ~HttpServer();
    // Binds host:port (0: a free port); returns the port, or -1 when it cannot bind.
    int bind(const std::string& host, int port);
    void serve(); // blocks until stop()
    void stop();

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

} // namespace gs::workbench
