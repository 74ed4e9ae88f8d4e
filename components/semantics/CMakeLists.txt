# SAGE's semantic layer (paper §3; docs/sage.md), all core (no DDS):
#   sage_semantics_memory  object-based semantic memory on the TSDF (§3.2), region embeddings,
#                          object frontiers for the SOP (§3.4), a saved memory re-queried
#   sage_semantics_cache   temporal observation cache and frontier embeddings e_F / c_F (§3.3)
#   sage_semantics_policy  the unified semantic-geometric cost (§3.5) and the semantic-only
#                          ablation as planning::CostPolicy
# depth_frame.h (header-only) is the RGB-D observation both memory and cache read.
sage_library(NAME sage_semantics_memory CORE
  SOURCES
    semantic_memory.cc
    object_frontiers.cc
    requery.cc
  DEPS
    sage_clip
    sage_mapping
    sage_planning_search
    sage_planning_frontiers
    sage_common)
sage_test(NAME semantics_memory_test
  SOURCES
    semantic_memory_test.cc
    object_frontiers_test.cc
  DEPS sage_semantics_memory)

sage_library(NAME sage_semantics_cache CORE
  SOURCES temporal_cache.cc
  DEPS sage_clip sage_mapping sage_planning_frontiers sage_common)
sage_test(NAME semantics_cache_test
  SOURCES temporal_cache_test.cc
  DEPS sage_semantics_cache)

sage_library(NAME sage_semantics_policy CORE
  SOURCES sage_cost.cc
  DEPS sage_planning_exploration sage_mission sage_common)
sage_test(NAME semantics_policy_test
  SOURCES sage_cost_test.cc
  DEPS sage_semantics_policy)

# sage_semantics: the pipeline (memory + cache + frontier store + object frontiers) as the
# SemanticField of the policies.
sage_library(NAME sage_semantics CORE
  SOURCES semantic_pipeline.cc
  DEPS sage_semantics_memory sage_semantics_cache sage_semantics_policy)
sage_test(NAME semantics_pipeline_test
  SOURCES semantic_pipeline_test.cc
  DEPS sage_semantics sage_planning_search)
