# The base: formatting, the strict JSON reader and file errors, atomic text files, the monotonic
# clock. Depends on nothing of ours.
robian_library(robian_base
  enum_names.h file_error.h format.h json_config.cc json_config.h monotonic_clock.h
  text_file.cc text_file.h
  PUBLIC nlohmann_json::nlohmann_json)
