# drum/study/: the paper's study over the mill's public API — the sweep (sharding, resume), the per-condition
# analysis, regime classification, the Eq. 6 fit, the report and its figures, and error against run time.
millsound_module(study PUBLIC millsound::drum millsound::acoustics nlohmann_json::nlohmann_json PRIVATE tomlplusplus::tomlplusplus TBB::tbb)

# The report's Python scripts (Debian's /usr/bin/python3 with python3-numpy, python3-matplotlib), run by
# `millsound report` (plot_report.py), `millsound predict ... --out` (plot_predict.py) or by hand (eq6_sensitivity.py, regime.py).
install(PROGRAMS report/plot_report.py report/plot_predict.py report/eq6_sensitivity.py report/regime.py DESTINATION ${MILLSOUND_REPORT_INSTALL_DIR})
