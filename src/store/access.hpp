#pragma once
// Private access to Project for the store's own translation units.

#include <cassert>
#include <memory>
#include <string>
#include <utility>

#include "boodle/store/project.hpp"
#include "sqlite.hpp"

namespace boodle::store::detail {

struct ProjectAccess {
  using DbPtr = std::unique_ptr<sqlite3, Project::DbCloser>;
  static Project make(std::filesystem::path dir, DbPtr db, std::string name, int version) {
    Project project(std::move(dir), std::move(db));
    project.name_ = std::move(name);
    project.schema_version_ = version;
    return project;
  }
  static sqlite3* db(const Project& project) {
    assert(project.db_ && "use of a moved-from Project");
    return project.db_.get();
  }
};

}  // namespace boodle::store::detail
