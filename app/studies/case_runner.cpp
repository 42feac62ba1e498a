// The studies' case runner: child processes here, MPI ranks there (case_runner.h).
#include "case_runner.h"

#include "runfile/version.h"

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#ifdef GS_HAVE_MPI
#include <mpi.h>
#endif

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <map>
#include <stdexcept>
#include <thread>

extern char** environ;

namespace gs::studies {

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

std::atomic<int> g_signal{0};
void onSignal(int sig) { g_signal = sig; }

void installHandlers() {
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
}

// How long a rank that has nothing to do sleeps before it looks again: short against a case
// (seconds to hours), long enough that a waiting rank costs no core (../shared/notes/mpi.md).
constexpr auto kIdle = std::chrono::milliseconds(20);

// Message tags between the coordinator (rank 0) and the other ranks.
enum Tag { kTagJob = 1, kTagEnd = 2, kTagInterrupt = 3, kTagStop = 4 };

// One job's process: the program is this binary; output appended to the log, after a line
// saying what starts; stdin from /dev/null; its own process group; told its parent's pid.
pid_t spawn(const Job& job) {
    const std::string self = selfPath();
    std::error_code ec;
    if (fs::path(job.log).has_parent_path()) fs::create_directories(fs::path(job.log).parent_path(), ec);
    if (std::FILE* f = std::fopen(job.log.c_str(), "a")) {
        std::string line = "== " + utcNow() + " grainscope";
        for (const auto& a : job.args) line += " " + a;
        std::fprintf(f, "%s\n", line.c_str());
        std::fclose(f);
    }
    std::vector<std::string> args = {self};
    args.insert(args.end(), job.args.begin(), job.args.end());
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    // The environment, plus the parent's pid (and without an earlier value of it).
    const std::string parent = std::string(kParentEnv) + "=" + std::to_string(getpid());
    std::vector<char*> env;
    for (char** e = environ; *e; ++e)
        if (std::strncmp(*e, kParentEnv, std::strlen(kParentEnv)) != 0 || (*e)[std::strlen(kParentEnv)] != '=')
            env.push_back(*e);
    std::string parent_copy = parent;
    env.push_back(parent_copy.data());
    env.push_back(nullptr);
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, job.log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, self.c_str(), &fa, &attr, argv.data(), env.data());
    posix_spawn_file_actions_destroy(&fa);
    posix_spawnattr_destroy(&attr);
    if (rc != 0) throw std::runtime_error(fmt::format("cannot start a process for {}: {}", job.id, std::strerror(rc)));
    return pid;
}

struct Running {
    std::size_t job = 0;
    Clock::time_point t0;
};

// Reaps one ended child of this process, if any: its pid, exit code and CPU time.
bool reap(pid_t& pid, int& code, double& cpu) {
    int status = 0;
    struct rusage ru {};
    pid = wait4(-1, &status, WNOHANG, &ru);
    if (pid <= 0) return false;
    code = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1;
    cpu = ru.ru_utime.tv_sec + ru.ru_utime.tv_usec * 1e-6 + ru.ru_stime.tv_sec + ru.ru_stime.tv_usec * 1e-6;
    return true;
}

double seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

#ifdef GS_HAVE_MPI
void sendText(int to, int tag, const std::string& text) {
    MPI_Send(text.data(), static_cast<int>(text.size()), MPI_CHAR, to, tag, MPI_COMM_WORLD);
}

// A message waiting for this rank (from `from`, or any rank with MPI_ANY_SOURCE), received.
bool receiveText(int from, int& source, int& tag, std::string& text) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(from, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) return false;
    int count = 0;
    MPI_Get_count(&st, MPI_CHAR, &count);
    text.assign(static_cast<std::size_t>(count), '\0');
    MPI_Recv(text.data(), count, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    source = st.MPI_SOURCE;
    tag = st.MPI_TAG;
    return true;
}
#endif

} // namespace

std::string selfPath() {
    std::error_code ec;
    const fs::path p = fs::read_symlink("/proc/self/exe", ec);
    return ec ? std::string("grainscope") : p.string();
}

bool launchedUnderMpi() {
    for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE", "PMI_RANK"})
        if (std::getenv(v)) return true;
    return false;
}

bool builtWithMpi() {
#ifdef GS_HAVE_MPI
    return true;
#else
    return false;
#endif
}

World startWorld() {
    World w;
    if (!launchedUnderMpi()) return w;
#ifdef GS_HAVE_MPI
    int inited = 0;
    MPI_Initialized(&inited);
    if (!inited) MPI_Init(nullptr, nullptr);
    MPI_Comm_rank(MPI_COMM_WORLD, &w.rank);
    MPI_Comm_size(MPI_COMM_WORLD, &w.size);
    return w;
#else
    // Every rank would run the whole study on its own: refuse instead.
    const char* size = std::getenv("OMPI_COMM_WORLD_SIZE");
    if (size && std::string(size) == "1") return w; // `mpirun -n 1`: the same as alone
    throw std::runtime_error("this grainscope was built without MPI (Debian's libopenmpi-dev was not installed when "
                             "it was built), so it cannot share a study among the ranks of mpirun or srun; run it "
                             "without them (it then uses this machine's cores), or rebuild with libopenmpi-dev");
#endif
}

void finishWorld(const World& w) {
#ifdef GS_HAVE_MPI
    if (w.size > 1 || launchedUnderMpi()) {
        int fin = 0;
        MPI_Finalized(&fin);
        if (!fin) MPI_Finalize();
    }
#else
    (void)w;
#endif
}

int runJobs(const World& w, const std::vector<Job>& jobs, int slots, const PoolCallbacks& cb) {
    installHandlers();
    const std::size_t n = jobs.size();
    std::vector<int> state(n, 0); // 0 waiting, 1 running, 2 ended
    std::map<std::string, std::size_t> index;
    for (std::size_t k = 0; k < n; ++k) index[jobs[k].id] = k;
    std::map<pid_t, Running> local;
    std::vector<int> busy(static_cast<std::size_t>(w.size), 0); // jobs running on each rank (rank 0: local)
    std::map<std::string, Clock::time_point> remote_t0;
    std::size_t ended = 0;
    bool told = false; // the workers were told of the interrupt
    auto end = [&](std::size_t k, const JobEnd& e) {
        state[k] = 2;
        ++ended;
        if (cb.ended) cb.ended(jobs[k], e);
    };
    auto ready = [&](std::size_t k) {
        if (jobs[k].after.empty()) return true;
        const auto it = index.find(jobs[k].after);
        return it == index.end() || state[it->second] == 2;
    };
    while (ended < n) {
        bool activity = false;
        // Hand out what is ready, in the list's order, to the first free place.
        for (std::size_t k = 0; k < n && !g_signal; ++k) {
            if (state[k] != 0 || !ready(k)) continue;
            int place = -1;
            for (int r = 0; r < w.size && place < 0; ++r)
                if (busy[static_cast<std::size_t>(r)] < slots) place = r;
            if (place < 0) break;
            if (cb.blocked) {
                if (std::string why = cb.blocked(jobs[k]); !why.empty()) {
                    JobEnd e;
                    e.exit_code = -1;
                    e.reason = std::move(why);
                    end(k, e);
                    activity = true;
                    continue;
                }
            }
            if (place == 0) {
                local[spawn(jobs[k])] = {k, Clock::now()};
            } else {
#ifdef GS_HAVE_MPI
                const nlohmann::json m = {{"id", jobs[k].id}, {"args", jobs[k].args}, {"log", jobs[k].log}};
                sendText(place, kTagJob, m.dump());
#endif
            }
            ++busy[static_cast<std::size_t>(place)];
            state[k] = 1;
            activity = true;
            if (cb.started) cb.started(jobs[k], place);
        }
        // The ends of this rank's children.
        pid_t pid = 0;
        int code = 0;
        double cpu = 0;
        while (reap(pid, code, cpu)) {
            const auto it = local.find(pid);
            if (it == local.end()) continue;
            JobEnd e;
            e.exit_code = code;
            e.cpu_s = cpu;
            e.wall_s = seconds(it->second.t0);
            const std::size_t k = it->second.job;
            local.erase(it);
            --busy[0];
            end(k, e);
            activity = true;
        }
#ifdef GS_HAVE_MPI
        // The ends reported by the other ranks.
        int source = 0, tag = 0;
        std::string text;
        while (w.size > 1 && receiveText(MPI_ANY_SOURCE, source, tag, text)) {
            if (tag != kTagEnd) continue;
            const nlohmann::json m = nlohmann::json::parse(text);
            const auto it = index.find(m.at("id").get<std::string>());
            if (it == index.end() || state[it->second] != 1) continue;
            JobEnd e;
            e.exit_code = m.at("exit_code").get<int>();
            e.wall_s = m.at("wall_s").get<double>();
            e.cpu_s = m.at("cpu_s").get<double>();
            e.rank = source;
            --busy[static_cast<std::size_t>(source)];
            end(it->second, e);
            activity = true;
        }
#endif
        if (g_signal) {
            if (!told) {
                told = true;
                for (const auto& [p, r] : local) kill(p, SIGINT);
#ifdef GS_HAVE_MPI
                for (int r = 1; r < w.size; ++r) sendText(r, kTagInterrupt, "");
#endif
            }
            bool any = !local.empty();
            for (int r = 1; r < w.size; ++r) any = any || busy[static_cast<std::size_t>(r)] > 0;
            if (!any) break;
        }
        if (!activity) std::this_thread::sleep_for(kIdle);
    }
    return g_signal ? 130 : 0;
}

void releaseRanks(const World& w) {
#ifdef GS_HAVE_MPI
    for (int r = 1; r < w.size; ++r) sendText(r, kTagStop, "");
#else
    (void)w;
#endif
}

int serveJobs(const World& w) {
    installHandlers();
#ifdef GS_HAVE_MPI
    std::map<pid_t, std::pair<std::string, Clock::time_point>> running;
    bool stop = false, interrupted = false, passed = false;
    while (!(stop && running.empty())) {
        bool activity = false;
        int source = 0, tag = 0;
        std::string text;
        while (receiveText(0, source, tag, text)) {
            activity = true;
            if (tag == kTagJob) {
                const nlohmann::json m = nlohmann::json::parse(text);
                Job job;
                job.id = m.at("id").get<std::string>();
                job.args = m.at("args").get<std::vector<std::string>>();
                job.log = m.at("log").get<std::string>();
                try {
                    running[spawn(job)] = {job.id, Clock::now()};
                } catch (const std::exception& e) {
                    std::fprintf(stderr, "grainscope study: rank %d: %s\n", w.rank, e.what());
                    const nlohmann::json r = {{"id", job.id}, {"exit_code", 127}, {"wall_s", 0.0}, {"cpu_s", 0.0}};
                    sendText(0, kTagEnd, r.dump());
                }
            } else if (tag == kTagInterrupt) {
                interrupted = true;
            } else if (tag == kTagStop) {
                stop = true;
            }
        }
        if ((interrupted || g_signal) && !passed) { // passed on once to the cases running here
            for (const auto& [p, r] : running) kill(p, SIGINT);
            passed = true;
        }
        pid_t pid = 0;
        int code = 0;
        double cpu = 0;
        while (reap(pid, code, cpu)) {
            const auto it = running.find(pid);
            if (it == running.end()) continue;
            const nlohmann::json r = {{"id", it->second.first}, {"exit_code", code},
                                      {"wall_s", seconds(it->second.second)}, {"cpu_s", cpu}};
            sendText(0, kTagEnd, r.dump());
            running.erase(it);
            activity = true;
        }
        if (!activity) std::this_thread::sleep_for(kIdle);
    }
    return g_signal ? 130 : 0;
#else
    (void)w;
    return 0;
#endif
}

} // namespace gs::studies
