find_package(GTest REQUIRED)

set(SPAMGUV_TEST_ENV "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1;OMPI_MCA_rmaps_base_oversubscribe=1")
set(SPAMGUV_OPTIONS_LEFT_FAIL "Option left|WARNING! There are options you set that were not used")

add_library(spamguv_test_main OBJECT test_main.cpp)
target_include_directories(spamguv_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(spamguv_test_main PUBLIC spamguv_core GTest::gtest)

function(spamguv_gtest name label)
  add_executable(${name} ${ARGN} $<TARGET_OBJECTS:spamguv_test_main>)
  target_link_libraries(${name} PRIVATE spamguv_core GTest::gtest)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  add_test(NAME ${name} COMMAND ${name} -options_left)
  set_tests_properties(${name} PROPERTIES LABELS "${label}" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
    FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}")
endfunction()

spamguv_gtest(unit_tests unit
  unit/test_kernel.cpp unit/test_particles.cpp unit/test_neighbours.cpp unit/test_geometry.cpp
  unit/test_operators.cpp unit/test_curvature.cpp unit/test_scene.cpp unit/test_composition.cpp
  unit/test_membrane.cpp)
spamguv_gtest(convergence_tests convergence convergence/test_laplacian_convergence.cpp)

# the same binary under two ranks: parallel results against a serial build inside the run
add_executable(mpi_tests mpi/test_parallel.cpp mpi/test_parallel_membrane.cpp $<TARGET_OBJECTS:spamguv_test_main>)
target_link_libraries(mpi_tests PRIVATE spamguv_core GTest::gtest)
target_include_directories(mpi_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME mpi_tests COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:mpi_tests> -options_left)
set_tests_properties(mpi_tests PROPERTIES LABELS "mpi" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}|\\[  FAILED  \\]")

# whole-program runs: each scene on 1 and 2 ranks, all options used
foreach(scene vesicle rough-vesicle patch)
  add_test(NAME scene_${scene}_np1 COMMAND $<TARGET_FILE:spamguv> -scene ${scene} -options_left)
  add_test(NAME scene_${scene}_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2
    $<TARGET_FILE:spamguv> -scene ${scene} -options_left)
  set_tests_properties(scene_${scene}_np1 scene_${scene}_np2 PROPERTIES LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
    PASS_REGULAR_EXPRESSION "There are no unused options")
endforeach()

# composition scenes: a short stretch of each on 1 and 2 ranks
foreach(scene smooth-static-ch smooth-static-lg rough-static-ch rough-static-lg flat-spinodal smooth-dent-ch smooth-dent-lg)
  add_test(NAME scene_${scene}_np1 COMMAND $<TARGET_FILE:spamguv> -scene ${scene} -ts_max_time 2
    -mon_file ${CMAKE_CURRENT_BINARY_DIR}/${scene}_np1.csv -options_left)
  add_test(NAME scene_${scene}_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:spamguv>
    -scene ${scene} -ts_max_time 2 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/${scene}_np2.csv -options_left)
  set_tests_properties(scene_${scene}_np1 scene_${scene}_np2 PROPERTIES LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
    PASS_REGULAR_EXPRESSION "reached t = 2\\. us \\(CONVERGED_TIME\\)")
endforeach()

# the Lambda* = 4 dented scenes differ from the Lambda* = 8 ones by one value: one rank
foreach(scene smooth-dent-ch-l4 smooth-dent-lg-l4)
  add_test(NAME scene_${scene}_np1 COMMAND $<TARGET_FILE:spamguv> -scene ${scene} -ts_max_time 2
    -mon_file ${CMAKE_CURRENT_BINARY_DIR}/${scene}_np1.csv -options_left)
  set_tests_properties(scene_${scene}_np1 PROPERTIES LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
    PASS_REGULAR_EXPRESSION "reached t = 2\\. us \\(CONVERGED_TIME\\)")
endforeach()

# the other splitting and the seed's advection term, on the cheap LG scene
foreach(variant "strang;-couple_splitting;strang" "advection;-couple_advection;seed")
  list(GET variant 0 tag)
  list(SUBLIST variant 1 2 opts)
  add_test(NAME scene_smooth-dent-lg_${tag} COMMAND $<TARGET_FILE:spamguv> -scene smooth-dent-lg -ts_max_time 2 ${opts}
    -mon_file ${CMAKE_CURRENT_BINARY_DIR}/smooth-dent-lg_${tag}.csv -options_left)
  set_tests_properties(scene_smooth-dent-lg_${tag} PROPERTIES LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
    PASS_REGULAR_EXPRESSION "reached t = 2\\. us \\(CONVERGED_TIME\\)")
endforeach()

# the whole 700 us of the dented CH scene (minutes): not in CI
add_test(NAME scene_smooth-dent-ch_full COMMAND $<TARGET_FILE:spamguv> -scene smooth-dent-ch -mon_progress 0
  -mon_file ${CMAKE_CURRENT_BINARY_DIR}/smooth-dent-ch_full.csv -options_left)
set_tests_properties(scene_smooth-dent-ch_full PROPERTIES LABELS "expensive" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "reached t = 700\\. us \\(CONVERGED_TIME\\)")

# bad input: each case must exit non-zero with its specific message
set(SPAMGUV_EXPECT_FAIL ${CMAKE_CURRENT_SOURCE_DIR}/expect_fail.sh)
function(spamguv_bad_input name regex)
  add_test(NAME bad_${name} COMMAND ${SPAMGUV_EXPECT_FAIL} "${regex}" $<TARGET_FILE:spamguv> ${ARGN})
  set_tests_properties(bad_${name} PROPERTIES LABELS "unit;bad-input" ENVIRONMENT "${SPAMGUV_TEST_ENV}")
endfunction()
spamguv_bad_input(sigma_zero "Option -spam_sigma = 0 is out of range" -spam_sigma 0)
spamguv_bad_input(sigma_negative "Option -spam_sigma = -1 is out of range" -spam_sigma -1)
spamguv_bad_input(rho_star_zero "Option -geom_rho_star = 0 is out of range" -geom_rho_star 0)
spamguv_bad_input(radius_negative "Option -geom_radius = -2 is out of range" -geom_radius -2)
spamguv_bad_input(too_few_particles "Option -geom_n = 5 is out of range: allowed 0 \\(from -geom_rho_star\\) or >= 10" -geom_n 5)
spamguv_bad_input(too_few_from_density "at least 10 are needed" -geom_rho_star 0.001)
spamguv_bad_input(unknown_laplacian "Unknown value 'fancy' for option -spam_laplacian; known values: seed, brookshaw, corrected" -spam_laplacian fancy)
spamguv_bad_input(unknown_scene "Unknown scene 'nowhere' \\(option -scene\\); known scenes: vesicle" -scene nowhere)
spamguv_bad_input(unknown_shape "Unknown value 'torus' for option -geom_shape" -geom_shape torus)
spamguv_bad_input(unknown_study "Unknown study 'fourier' \\(option -study\\)" -study fourier)
spamguv_bad_input(unknown_estimator "Unknown value 'magic' for option -curv_estimator" -curv_estimator magic)
spamguv_bad_input(axes_count "Option -geom_axes needs exactly 3 values" -geom_shape ellipsoid -geom_axes 1,2)
spamguv_bad_input(degree_range "Option -spam_corrected_degree = 7 is out of range" -spam_corrected_degree 7)
spamguv_bad_input(corrected_too_few "The corrected operator of degree 4 needs at least 16 neighbours" -spam_laplacian corrected -spam_corrected_neighbours 8)
spamguv_bad_input(constraint_tol "Option -geom_constraint_tol = 2 is out of range" -geom_constraint_tol 2)
spamguv_bad_input(patch_small "Option -geom_patch_side = 5 is out of range: allowed \\[8, inf\\)" -scene patch -geom_patch_side 5)
spamguv_bad_input(unknown_ts_type "Unknown TS type: nosuch" -scene smooth-static-ch -ts_type nosuch)
spamguv_bad_input(unknown_potential "Unknown value 'sextic' for option -fe_potential; known values: landau, quartic" -scene smooth-static-ch -fe_potential sextic)
spamguv_bad_input(n_not_above_m "Options -fe_n = 2 and -fe_m = 2 need n > m" -scene smooth-static-ch -fe_n 2)
spamguv_bad_input(negative_mobility "Option -comp_mobility = -1 is out of range" -scene smooth-static-ch -comp_mobility -1)
spamguv_bad_input(bad_expression "Option -init_expression 'z \\+\\* 2' does not parse" -scene smooth-static-ch -init_type expression -init_expression "z +* 2")
spamguv_bad_input(missing_init_file "Option -init_file: cannot read /nonexistent/phi.h5" -scene smooth-static-ch -init_type file -init_file /nonexistent/phi.h5)
spamguv_bad_input(explicit_with_implicit_type "-comp_formulation explicit needs an explicit -ts_type" -scene smooth-static-ch -comp_formulation explicit -ts_type bdf)
spamguv_bad_input(unknown_dynamics "Unknown value 'ginzburg' for option -comp_dynamics" -scene smooth-static-ch -comp_dynamics ginzburg)
spamguv_bad_input(mem_eps_zero "Option -mem_eps = 0 is out of range" -scene smooth-dent-ch -mem_eps 0)
spamguv_bad_input(mem_eps_negative "Option -mem_eps = -10 is out of range" -scene smooth-dent-ch -mem_eps -10)
spamguv_bad_input(mem_damping_negative "Option -mem_damping = -0.1 is out of range" -scene smooth-dent-ch -mem_damping -0.1)
spamguv_bad_input(mem_cfl_unstable "Option -mem_cfl = 0.8 is out of range: allowed \\(0, 0.5\\]" -scene smooth-dent-ch -mem_cfl 0.8)
spamguv_bad_input(probe_too_deep "Option -probe_depth = 13 is out of range" -scene smooth-dent-ch -probe_depth 13)
spamguv_bad_input(probe_tip_wider "Option -probe_tip_radius = 4 is out of range" -scene smooth-dent-ch -probe_tip_radius 4)
spamguv_bad_input(forced_substep_unstable "Option -mem_substeps = 1 gives a substep of 1\\.? us, above the stable limit" -scene smooth-dent-ch -mem_substeps 1)
spamguv_bad_input(unknown_splitting "Unknown value 'yoshida' for option -couple_splitting" -scene smooth-dent-ch -couple_splitting yoshida)
spamguv_bad_input(scene_dir_missing "Cannot open options file /nonexistent/vesicle.opts" -scene_dir /nonexistent)

spamguv_gtest(dynamics_tests regression regression/test_dynamics.cpp)
