// Stub: the report renderer is being written (issue 6). Interfaces in document.hpp are the contract.
#include "report/document.hpp"

#include <nlohmann/json.hpp>

namespace imulab::report {

nlohmann::json to_json(const Document& document) { return {{"title", document.title}}; }
std::string render_html(const Document& document) { return "<!doctype html><title>" + document.title + "</title>"; }
Result<void> write_table_csvs(const Document&, const std::filesystem::path&) { return {}; }

}  // namespace imulab::report
