# drum/validation/: `millsound validate`, the Chung & Ooi (2011) single-contact DEM benchmarks run on the mill's
# single-contact driver (drum/single_contact.hpp) and checked against the published and analytic references.
millsound_module(validation PUBLIC millsound::drum PRIVATE nlohmann_json::nlohmann_json)

# The figures' script (Debian's /usr/bin/python3 with python3-matplotlib), run by `millsound validate`; installed
# beside the report's scripts, where the installed CLI looks.
install(PROGRAMS plot_validation.py DESTINATION ${MILLSOUND_REPORT_INSTALL_DIR})
