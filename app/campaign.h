#pragma once

/// @file
/// Campaign definitions: a grid of episodes (scenarios × varied settings × tries) written once,
/// not as copies of scenario files. `vfas campaign` runs them; this file reads and expands them.
///
/// ```yaml
/// name: handover
/// scenarios: [../handover_bowl.yaml, ../handover_bottle.yaml]   # relative to this file
/// vary:                          # every combination of these, applied to every scenario
///   human.participant: [p1, p2, p3]
/// tries: 3                       # try k runs with the scenario's seed + k
/// ```

#include <cstdint>
#include <string>
#include <vector>

#include "app/scenario.h"

namespace vfas::app {

/// One episode of a campaign.
struct CampaignEpisode {
  std::string id;                           ///< "handover_bowl/human.participant=p3/try2"
  std::string scenario_path;                ///< absolute
  std::vector<ScenarioOverride> overrides;  ///< the `vary` settings of this episode
  int try_index = 0;                        ///< 0-based; the seed is the scenario's + try_index
};

/// A campaign, expanded.
struct Campaign {
  std::string name;
  std::string source_path;
  std::vector<CampaignEpisode> episodes;  ///< scenario-major, then vary combinations, then tries
};

/// Reads and expands a campaign file. Throws ScenarioError (FILE:LINE:COLUMN: key: problem) on a
/// malformed file, an unknown key, a missing scenario file, an empty `vary` list or tries < 1.
/// The scenarios themselves are read by LoadEpisode.
Campaign LoadCampaign(const std::string& path);

/// The scenario of one episode: its file with the overrides applied and the try's seed.
Scenario LoadEpisode(const CampaignEpisode& episode);

}  // namespace vfas::app
