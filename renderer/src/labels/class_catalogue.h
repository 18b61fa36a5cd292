#pragma once
// The class catalogue of the labels: the categories an object's
// extras.sonar_class may name, each with its id (1..65535; 0 is the
// background, implicit). One definition, renderer/classes/sonar_classes.json,
// installed as share/sonarsim/classes.json; `sonar-render --classes FILE`
// reads another of the same format.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sonar {

struct ObjectClass {
  int id = 0;
  std::string name;
};

struct ClassCatalogue {
  std::string path;                  // where it was read from, for messages
  std::vector<ObjectClass> classes;  // in the file's order
  // The class named `name`, or null.
  const ObjectClass* find(const std::string& name) const;
  // "barrel, cannon, ...": the names, for messages.
  std::string names() const;
};

// The catalogue the programs read without --classes: $SONAR_CLASSES_FILE,
// else the one installed beside the program (../share/sonarsim/classes.json),
// else the source tree's.
std::string default_class_catalogue_path();

// Reads and checks a catalogue: {"classes": [{"id": 1, "name": "barrel"}, ...]},
// ids integers from 1 to 65535 and names matching ^[a-z][a-z0-9_]*$, both
// unique. Throws InputError(path, "field classes[i].name", ...) at the first fault.
ClassCatalogue load_class_catalogue(const std::string& path);

// [{"id": 1, "name": "barrel"}, ...], as read (the manifest's labels.classes).
nlohmann::json to_json(const ClassCatalogue& catalogue);

}  // namespace sonar
