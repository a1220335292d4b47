// The production runner of a sweep condition: millsound::run (from a shared settled bed when given), or
// millsound::resume for a checkpoint.
#include "millsound/study/sweep.hpp"

namespace millsound::study {

Runner default_runner() {
  return [](const RunRequest& req) {
    RunOptions opt;
    opt.out_dir = req.out_dir;
    opt.threads = req.threads;
    opt.stop = req.stop;
    opt.on_progress = req.on_progress;
    if (req.resume) return millsound::resume(opt);
    return req.bed ? millsound::run(*req.scene, opt, *req.bed, req.charge_settle_wall) : millsound::run(*req.scene, opt);
  };
}

}  // namespace millsound::study
