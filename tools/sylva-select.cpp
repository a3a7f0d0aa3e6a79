// sylva-select: MRMR ranking (Ding & Peng 2005) of the feature columns of a CSV.
#include "common/cli.hpp"

#include "sylva/features/feature_table.hpp"
#include "sylva/features/mrmr.hpp"
#include "sylva/io/detail/atomic_file.hpp"
#include "sylva/report/json.hpp"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace {

const char* usage =
    "usage: sylva-select FEATURES.csv --label COLUMN [options]\n"
    "\n"
    "Ranks the feature columns of FEATURES.csv (as written by sylva-features, with a label\n"
    "column, e.g. --keep classification) by minimum redundancy / maximum relevance\n"
    "(Ding & Peng 2005): mutual information with the label minus the mean mutual\n"
    "information with the features chosen before. Prints the ranking.\n"
    "options:\n"
    "  --label COLUMN       integer class column (required)\n"
    "  --features a,b,..    rank only these columns (default: all but the label, x, y, z, valid)\n"
    "  --exclude a,b,..     drop these columns as well\n"
    "  --ignore L1,L2       drop rows with these labels (e.g. -1 unlabelled, 0 never classified)\n"
    "  --top N              length of the ranking (default: all)\n"
    "  --bins B             equal-width bins per feature (default 10)\n"
    "  --discretisation equal_width|mean_std   (mean_std: 3 states at mean +- sigma)\n"
    "  --criterion mid|miq  difference (default) or quotient form\n"
    "  --keep-invalid       use rows whose neighbourhood was invalid (valid = 0)\n"
    "  --out FILE.csv       ranking as CSV: rank,name,relevance,redundancy,score\n"
    "  --json FILE          report: label, rows_used, criterion, ranking, selected\n"
    "  --quiet, --help\n";

std::vector<std::string> split_list(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ','))
    if (!item.empty()) out.push_back(item);
  return out;
}
std::vector<int> int_list(const std::string& s) {
  std::vector<int> out;
  for (const auto& item : split_list(s)) {
    char* end = nullptr;
    const long v = std::strtol(item.c_str(), &end, 10);
    if (*end != '\0') throw sylva::cli::UsageError("--ignore expects integers, got '" + item + "'");
    out.push_back(static_cast<int>(v));
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  return sylva::cli::run("sylva-select", usage, [&] {
    sylva::cli::Args args(argc, argv, {"keep-invalid"});
    if (args.help()) {
      std::fputs(usage, stdout);
      return 0;
    }
    args.allow({"label", "features", "exclude", "ignore", "top", "bins", "discretisation", "criterion", "keep-invalid", "out"});
    if (args.positional().size() != 1) throw sylva::cli::UsageError("expected one FEATURES.csv");
    if (!args.has("label")) throw sylva::cli::UsageError("--label COLUMN is required");
    sylva::features::MrmrOptions o;
    const long top = args.integer("top", 0), bins = args.integer("bins", 10);
    if (top < 0) throw sylva::cli::UsageError("--top must be >= 0");
    if (bins < 2) throw sylva::cli::UsageError("--bins must be >= 2");
    o.max_features = static_cast<std::size_t>(top);
    o.bins = static_cast<std::size_t>(bins);
    const std::string disc = args.get("discretisation", "equal_width"), crit = args.get("criterion", "mid");
    if (disc == "mean_std") o.discretisation = sylva::features::Discretisation::mean_std;
    else if (disc != "equal_width") throw sylva::cli::UsageError("--discretisation must be equal_width or mean_std");
    if (crit == "miq") o.criterion = sylva::features::MrmrCriterion::miq;
    else if (crit != "mid") throw sylva::cli::UsageError("--criterion must be mid or miq");
    o.skip_invalid_rows = !args.has("keep-invalid");

    const std::string path = args.positional()[0], label = args.get("label");
    const sylva::features::FeatureTable all = sylva::features::read_csv(path);
    if (!all.has(label)) sylva::fail(path, ": no label column '", label, "'");
    const std::vector<int> labels_all = all.labels(label);
    const std::vector<int> ignore = int_list(args.get("ignore"));
    std::vector<std::size_t> rows;
    for (std::size_t r = 0; r < all.rows; ++r)
      if (std::find(ignore.begin(), ignore.end(), labels_all[r]) == ignore.end()) rows.push_back(r);
    if (rows.empty()) sylva::fail(path, ": no rows left after --ignore");
    sylva::features::FeatureTable t = all.rows_at(rows);
    std::vector<int> labels;
    for (auto r : rows) labels.push_back(labels_all[r]);
    if (args.has("features")) {
      t = t.select(split_list(args.get("features")));
    } else {
      std::vector<std::string> drop = {label, "x", "y", "z"};
      t = t.without(drop);
    }
    t = t.without(split_list(args.get("exclude")));
    if (t.columns() == 0) sylva::fail(path, ": no feature columns to rank");
    const auto r = sylva::features::mrmr(t, labels, o);

    if (!args.quiet()) {
      std::printf("MRMR (%s, %s) of %zu features on %zu rows, label '%s'\n", crit.c_str(), disc.c_str(), t.columns(),
                  r.rows_used, label.c_str());
      std::printf("%4s  %-24s %10s %10s %10s\n", "rank", "feature", "relevance", "redundancy", "score");
      for (std::size_t i = 0; i < r.ranking.size(); ++i)
        std::printf("%4zu  %-24s %10.5f %10.5f %10.5f\n", i + 1, r.ranking[i].name.c_str(), r.ranking[i].relevance,
                    r.ranking[i].redundancy, r.ranking[i].score);
    }
    if (args.has("out")) {
      std::ostringstream os;
      os << "rank,name,relevance,redundancy,score\n";
      char buf[128];
      for (std::size_t i = 0; i < r.ranking.size(); ++i) {
        std::snprintf(buf, sizeof buf, "%zu,%s,%.9g,%.9g,%.9g\n", i + 1, r.ranking[i].name.c_str(), r.ranking[i].relevance,
                      r.ranking[i].redundancy, r.ranking[i].score);
        os << buf;
      }
      sylva::io::detail::write_text_file(args.get("out"), os.str());
    }
    if (args.has("json")) {
      sylva::report::Json j = sylva::report::Json::object();
      j["input"] = path;
      j["label"] = label;
      j["rows_used"] = static_cast<unsigned long>(r.rows_used);
      j["criterion"] = crit;
      j["discretisation"] = disc;
      sylva::report::Json rank = sylva::report::Json::array();
      for (std::size_t i = 0; i < r.ranking.size(); ++i) {
        sylva::report::Json e = sylva::report::Json::object();
        e["rank"] = static_cast<unsigned long>(i + 1);
        e["name"] = r.ranking[i].name;
        e["relevance"] = r.ranking[i].relevance;
        e["redundancy"] = r.ranking[i].redundancy;
        e["score"] = r.ranking[i].score;
        rank.push_back(e);
      }
      j["ranking"] = rank;
      j["selected"] = r.names();
      sylva::io::detail::write_text_file(args.get("json"), j.dump() + "\n");
    }
    return 0;
  });
}
