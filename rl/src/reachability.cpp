// Dijkstra written by hand: a few lines over the flat edge list, where a graph library would need
// the edges copied into its own types.
#include "hopnav/rl/reachability.hpp"

#include <algorithm>
#include <limits>
#include <queue>
#include <vector>

#include "hopnav/core/error.hpp"
#include "hopnav/rl/transitions.hpp"

namespace hopnav::rl {

Reachability observed_reachability(const HopSamples& samples, const Scenario& scenario, std::int64_t facets) {
  if (facets < 1) throw InputError("reachability", "the body has no facets");
  if (scenario.goals.empty()) throw InputError(scenario.file, "scenario '" + scenario.name + "' has no goal");
  const Transitions t = label_transitions(samples, scenario);
  const std::int64_t goal = facets;  // one node for every goal
  std::vector<std::int64_t> begin(static_cast<std::size_t>(facets) + 2, 0);
  struct Edge {
    std::int64_t to;
    double time;
  };
  std::vector<std::int64_t> from;
  std::vector<Edge> edges;
  std::vector<std::int64_t> sources;
  const double near = scenario.goals.front().radius_m;
  double nearest = std::numeric_limits<double>::infinity();
  std::int64_t nearest_facet = -1;
  for (Eigen::Index i = 0; i < t.rows(); ++i) {
    const auto s = static_cast<Eigen::Index>(t.sample[static_cast<std::size_t>(i)]);
    const std::int64_t a = samples.start_facet(s), b = samples.end_facet(s);
    if (a < 0 || a >= facets) throw InputError("reachability", "a sample's start facet lies outside the body's faces");
    const double distance = (t.start.row(i).transpose() - scenario.start).norm();
    if (distance <= near) sources.push_back(a);
    if (distance < nearest) {
      nearest = distance;
      nearest_facet = a;
    }
    const auto event = static_cast<HopEvent>(t.event(i));
    if (event == HopEvent::goal) {
      from.push_back(a);
      edges.push_back({goal, t.time_s(i)});
    } else if (event == HopEvent::none) {
      if (b < 0 || b >= facets) throw InputError("reachability", "a sample's end facet lies outside the body's faces");
      from.push_back(a);
      edges.push_back({b, t.time_s(i)});
    }
  }
  if (sources.empty() && nearest_facet >= 0) sources.push_back(nearest_facet);  // a sparse dataset: the closest start
  // Adjacency by counting sort on the start facet.
  for (const std::int64_t a : from) ++begin[static_cast<std::size_t>(a) + 1];
  for (std::size_t k = 1; k < begin.size(); ++k) begin[k] += begin[k - 1];
  std::vector<Edge> adjacent(edges.size());
  std::vector<std::int64_t> fill(begin.begin(), begin.end() - 1);
  for (std::size_t e = 0; e < edges.size(); ++e) adjacent[static_cast<std::size_t>(fill[static_cast<std::size_t>(from[e])]++)] = edges[e];

  const double inf = std::numeric_limits<double>::infinity();
  std::vector<double> best(static_cast<std::size_t>(facets) + 1, inf);
  std::vector<int> hops(static_cast<std::size_t>(facets) + 1, 0);
  using Item = std::pair<double, std::int64_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> queue;
  for (const std::int64_t s : sources) {
    if (best[static_cast<std::size_t>(s)] > 0.0) {
      best[static_cast<std::size_t>(s)] = 0.0;
      queue.push({0.0, s});
    }
  }
  Reachability r;
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > best[static_cast<std::size_t>(u)]) continue;
    if (u == goal) break;
    ++r.facets_reached;
    for (std::int64_t e = begin[static_cast<std::size_t>(u)]; e < begin[static_cast<std::size_t>(u) + 1]; ++e) {
      const Edge& edge = adjacent[static_cast<std::size_t>(e)];
      const double nd = d + edge.time;
      if (nd < best[static_cast<std::size_t>(edge.to)]) {
        best[static_cast<std::size_t>(edge.to)] = nd;
        hops[static_cast<std::size_t>(edge.to)] = hops[static_cast<std::size_t>(u)] + 1;
        queue.push({nd, edge.to});
      }
    }
  }
  if (best[static_cast<std::size_t>(goal)] < inf) {
    r.reachable = true;
    r.time_s = best[static_cast<std::size_t>(goal)];
    r.hops = hops[static_cast<std::size_t>(goal)];
  }
  return r;
}

}  // namespace hopnav::rl
