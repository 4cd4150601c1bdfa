// The store's schema as ordered migrations: migration i (0-based) takes the
// database from version i to i + 1. Never edit a released migration; append.
#ifndef LAMINATE_SERVER_STORE_SCHEMA_H_
#define LAMINATE_SERVER_STORE_SCHEMA_H_

#include <string>
#include <vector>

namespace laminate::server {

const std::vector<std::string>& SchemaMigrations();

}  // namespace laminate::server

#endif  // LAMINATE_SERVER_STORE_SCHEMA_H_
