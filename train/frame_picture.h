#pragma once
// The evaluation's picture (of `meshret demo` and `meshret eval --out DIR`): the evaluated triple
// where Copy penetrates the most, at its worst frame (or, when Copy penetrates nowhere, the triple
// where it loses the most contact, at the middle frame), as panels side by side: the source, Copy,
// the model (when there is one) and Copy+refine (when the evaluation refined), each labelled with
// its method, character and share of arm vertices inside the torso, those painted red.

#include <string>
#include <vector>

#include "meshret/model.h"
#include "train/dataset.h"
#include "train/evaluation.h"

namespace meshret::train {

struct FramePicture {
  std::string path, description;  // what the panels show, for the log
  std::string error;               // empty when written
};

// `rows` are evaluate_dataset's for d with these options; model may be null.
FramePicture write_frame_picture(const std::string& path, const data::Dataset& d, const std::vector<EvalRow>& rows,
                                 MeshRetModel<float>* model, const EvalOptions& options);

}  // namespace meshret::train
