#pragma once
/// @file graph.hpp
/// @brief Umbrella header of sylva/graph: graphs, cliques, consistency graphs and
///        tree-top graph registration.
#include "sylva/graph/cloud_tree_tops.hpp"
#include "sylva/graph/consistency_graph.hpp"
#include "sylva/graph/dimacs.hpp"
#include "sylva/graph/maximal_cliques.hpp"
#include "sylva/graph/maximum_clique.hpp"
#include "sylva/graph/tree_registration.hpp"
#include "sylva/graph/tree_registration_experiment.hpp"
#include "sylva/graph/tree_tops_io.hpp"
#include "sylva/graph/undirected_graph.hpp"
