// A short pile through the C API from C++ (f = 2): a 10 D bottom fills within a few dozen insertions, then
// grains leave over the open right end. Checks the bookkeeping a harness relies on: every
// inserted grain is either in the system or has left as exactly one outflow event; events are
// never lost even when collected through a tiny buffer; ids are unique; grains stay in the box.
#include <cmath>
#include <cstdio>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "magpile.h"

namespace {

void ok(magpile_status s, const char *what) {
    if (s != MAGPILE_OK) {
        char msg[512];
        magpile_last_error(msg, sizeof msg);
        throw std::runtime_error(std::string(what) + ": " + magpile_status_string(s) + ": " + msg);
    }
}

// RAII owner of a simulation handle.
class Sim {
  public:
    explicit Sim(const magpile_config &c) { ok(magpile_sim_create(&c, &sim_), "create"); }
    ~Sim() { magpile_sim_free(sim_); }
    Sim(const Sim &) = delete;
    Sim &operator=(const Sim &) = delete;
    magpile_sim *get() const { return sim_; }

    std::vector<double> positions() const {
        size_t n = 0;
        ok(magpile_sim_get_positions(sim_, nullptr, 0, &n), "size");
        std::vector<double> p(n);
        ok(magpile_sim_get_positions(sim_, p.data(), p.size(), &n), "positions");
        return p;
    }
    std::vector<uint64_t> ids() const {
        size_t n = 0;
        ok(magpile_sim_get_ids(sim_, nullptr, 0, &n), "size");
        std::vector<uint64_t> v(n);
        ok(magpile_sim_get_ids(sim_, v.data(), v.size(), &n), "ids");
        return v;
    }

  private:
    magpile_sim *sim_ = nullptr;
};

int failures = 0;
void check(bool c, const char *what) {
    if (!c) {
        std::fprintf(stderr, "check failed: %s\n", what);
        failures++;
    }
}

}  // namespace

int main() {
    try {
        magpile_config c;
        ok(magpile_config_paper(MAGPILE_SET_A, 2.0, &c, sizeof c), "config");
        check(c.removal == MAGPILE_REMOVAL_BEYOND_CUTOFF_BELOW_BOTTOM, "the default removal rule");
        c.bottom_length_diameters = 10.0;
        c.insertion_count = 150;
        Sim sim(c);
        double mean_d = 0, length = 0;
        ok(magpile_sim_get_mean_diameter(sim.get(), &mean_d), "mean d");
        ok(magpile_sim_get_bottom_length(sim.get(), &length), "length");
        check(std::fabs(length - 10.0 * mean_d) < 1e-15, "bottom length = 10 mean diameters");

        std::set<uint64_t> left;
        uint64_t last_step = 0;
        magpile_outflow_event buf[3];  // deliberately tiny
        for (int chunk = 0; chunk < 50; chunk++) {
            ok(magpile_sim_step(sim.get(), 10000), "step");
            size_t taken = 0, remaining = 1;
            while (remaining > 0) {
                ok(magpile_sim_take_outflow(sim.get(), buf, 3, &taken, &remaining), "outflow");
                for (size_t i = 0; i < taken; i++) {
                    check(left.insert(buf[i].id).second, "each grain leaves once");
                    check(buf[i].step >= last_step, "events in step order");
                    last_step = buf[i].step;
                }
                if (taken == 0) break;
            }
        }
        magpile_insertion_stats st;
        uint64_t n = 0, total = 0;
        ok(magpile_sim_get_insertion_stats(sim.get(), &st), "stats");
        ok(magpile_sim_get_particle_count(sim.get(), &n), "count");
        ok(magpile_sim_get_outflow_total(sim.get(), &total), "total");
        std::printf("inserted %llu, in system %llu, left %llu, shifted %llu\n",
                    (unsigned long long)st.inserted, (unsigned long long)n,
                    (unsigned long long)total, (unsigned long long)st.shifted_insertions);
        check(st.inserted == 150, "all 150 inserted within 5e5 steps");
        check(total == left.size(), "every outflow event was collected");
        check(st.inserted == n + total, "inserted = in system + left");
        check(total > 50, "a 10 D bottom overflows: most grains leave");

        auto ids = sim.ids();
        std::set<uint64_t> unique(ids.begin(), ids.end());
        check(unique.size() == ids.size(), "ids unique");
        for (uint64_t id : ids) check(left.count(id) == 0, "a grain that left is not in the system");
        auto p = sim.positions();
        double cutoff = 6.25 * mean_d;
        for (size_t i = 0; i < p.size(); i += 2) {
            check(p[i] > 0.0, "right of the left wall");
            // Not inside the bottom plate (segment y = 0, 0 <= x <= L). Grains may hang below
            // the corner in magnetic chains, so "below y = 0" alone is allowed. A Hertz
            // contact under a small pile's weight stays far below 5 % of a radius.
            double cx = std::fmin(std::fmax(p[i], 0.0), length);
            double gap = std::hypot(p[i] - cx, p[i + 1]);
            check(gap >= 0.95 * 0.35e-3, "not inside the bottom plate");
            // The default removal rule: a grain fallen below the bottom's level is gone once
            // farther than the cutoff from the corner (above that level it may stand on the
            // pile's end beyond the cutoff).
            double dx = p[i] - length, dy = p[i + 1];
            check(dy >= 0.0 || dx * dx + dy * dy <= cutoff * cutoff * (1 + 1e-12),
                  "no grain below the bottom's level beyond the removal distance");
        }
        size_t nc = 0;
        ok(magpile_sim_get_contacts(sim.get(), nullptr, 0, &nc), "contacts");
        std::vector<magpile_contact> contacts(nc);
        ok(magpile_sim_get_contacts(sim.get(), contacts.data(), nc, &nc), "contacts");
        for (const auto &k : contacts) check(k.normal_force >= 0.0, "contacts never pull");
        check(nc > n / 2, "a resting pile is full of contacts");
    } catch (const std::exception &e) {
        std::fprintf(stderr, "error: %s\n", e.what());
        return 1;
    }
    if (failures) return 1;
    std::printf("test_pile (C++): all checks passed\n");
    return 0;
}
