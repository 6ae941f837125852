# Plant simulator (C++17, Eigen). Models and scenario loader arrive with issue [3/11].
