// Hosts the precompiled torch/torch.h that learning/ and its tests reuse
// (learning/CMakeLists.txt): built with torch's flags alone, so targets that
// add their own definitions can still reuse it. Intentionally empty.
