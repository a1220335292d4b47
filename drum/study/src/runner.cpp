// The production runner of a sweep condition: millsound::run, or millsound::resume for a checkpoint.
#include "millsound/study/sweep.hpp"

namespace millsound::study {

Runner default_runner() {
  return [](const RunRequest& req) {
    RunOptions opt;
    opt.out_dir = req.out_dir;
    opt.threads = req.threads;
    opt.stop = req.stop;
    opt.on_progress = req.on_progress;
    return req.resume ? millsound::resume(opt) : millsound::run(*req.scene, opt);
  };
}

}  // namespace millsound::study
