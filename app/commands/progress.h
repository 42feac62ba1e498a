// The progress line: on a terminal, one line rewritten twice a second; in a log,
// a line every few seconds. Phase, t, f/f0, strain, M_s, steps/s and ETA.
#pragma once

#include "engine/runner.h"

#include <chrono>
#include <cstdio>

namespace gs {

class Progress : public Observer {
public:
    Progress(std::FILE* out, bool terminal, double log_every_seconds = 5.0);
    Needs needs() const override { return kQContacts; } // M_s
    void onTick(const Simulation& sim) override;
    void onSample(const Simulation& sim, const Sample& s) override;
    void onPhase(const Simulation& sim, Phase phase) override;
    void onFailure(const Simulation& sim) override;
    void finish(); // ends the terminal line

private:
    void print(const Simulation& sim);

    std::FILE* out_;
    bool terminal_;
    double every_;
    std::chrono::steady_clock::time_point start_, last_;
    std::int64_t start_step_ = -1;
    std::int64_t last_step_ = -1;
    double rate_ = 0; // steps/s over the last interval
    Real last_sliding_ = 0;
    bool dirty_ = false;
};

const char* phaseName(Phase p);

} // namespace gs
