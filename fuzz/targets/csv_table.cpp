// Headed CSV tables (util/csv.h: dofs.csv, expression.csv, ground_truth.csv) and point lists:
// parse; every field of a parsed table is a finite number or refused by name, and a table's rows
// have as many fields as its header.
#include "fuzz_target.h"
#include "util/csv.h"

FACECAP_FUZZ_TARGET(csv_table) {
  using namespace facecap;
  using namespace facecap::fuzz;
  const std::string source = "fuzz.csv";
  CsvTable t;
  if (ParsesOrRejects(source, [&] { t = ParseCsvTable(std::string(data), source); })) {
    if (t.rows.size() != t.lines.size()) Fail("a row without its line");
    for (size_t r = 0; r < t.rows.size(); ++r) {
      if (t.rows[r].size() != t.columns.size()) Fail("a row with another field count than the header");
      for (size_t c = 0; c < t.columns.size(); ++c) {
        ParsesOrRejects(source, [&] { t.Number(r, static_cast<int>(c)); });
      }
    }
  }
  ParsesOrRejects(source, [&] { ParsePointsCsv(std::string(data), source, true); });
}
