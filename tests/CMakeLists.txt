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
  unit/test_operators.cpp unit/test_curvature.cpp unit/test_scene.cpp unit/test_composition.cpp unit/test_output.cpp
  unit/test_membrane.cpp unit/test_cotangent.cpp unit/test_geometry_cache.cpp
  unit/test_ch_preconditioner.cpp unit/test_surface_hierarchy.cpp)
# thermal noise against the equilibrium mode statistics, on one rank and (the same binary) on two
spamguv_gtest(statistics_tests statistics statistics/test_noise_statistics.cpp)
add_test(NAME statistics_tests_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2
  $<TARGET_FILE:statistics_tests> -options_left)
set_tests_properties(statistics_tests_np2 PROPERTIES LABELS "statistics" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}|\\[  FAILED  \\]")
spamguv_gtest(convergence_tests convergence convergence/test_laplacian_convergence.cpp)
spamguv_gtest(time_space_convergence_tests convergence convergence/test_time_space_convergence.cpp)

# the same binary under two ranks: parallel results against a serial build inside the run
add_executable(mpi_tests mpi/test_parallel.cpp mpi/test_parallel_membrane.cpp mpi/test_parallel_cache.cpp
  $<TARGET_OBJECTS:spamguv_test_main>)
target_link_libraries(mpi_tests PRIVATE spamguv_core GTest::gtest)
target_include_directories(mpi_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME mpi_tests COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:mpi_tests> -options_left)
set_tests_properties(mpi_tests PROPERTIES LABELS "mpi" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}|\\[  FAILED  \\]")

# whole-program runs: each scene on 1 and 2 ranks, all options used
# geometry scenes, on 1 and 2 ranks, assert what geometry fixes: the area (4 pi R^2 for R = 12.6 um,
# L^2 for the 24 um patch), about 6 neighbours within sigma at rho* = 2 (Eq 44), the smooth
# vesicle's particles on the sphere to round-off, and the calibrated mean H = -1/R
set(SPAMGUV_GEOM_NB "neighbours within sigma: mean (5\\.9|6\\.0)[0-9]")
set(SPAMGUV_GEOM_H "H \\[1/um\\]: mean -0\\.1587[0-9] \\(sphere of equal area: -0\\.15873\\)")
set(SPAMGUV_GEOM_vesicle "area 1995\\.04 um\\^2.*max offset from surface [0-9.]+e-1[0-9] um.*${SPAMGUV_GEOM_NB}.*${SPAMGUV_GEOM_H}")
set(SPAMGUV_GEOM_rough-vesicle "area 1995\\.04 um\\^2.*${SPAMGUV_GEOM_NB}.*${SPAMGUV_GEOM_H}")
set(SPAMGUV_GEOM_patch "area 576\\.00 um\\^2.*max offset from surface 0\\.000e\\+00 um.*${SPAMGUV_GEOM_NB}")
foreach(scene vesicle rough-vesicle patch)
  add_test(NAME scene_${scene}_np1 COMMAND $<TARGET_FILE:spamguv> -scene ${scene} -options_left)
  add_test(NAME scene_${scene}_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2
    $<TARGET_FILE:spamguv> -scene ${scene} -options_left)
  set_tests_properties(scene_${scene}_np1 scene_${scene}_np2 PROPERTIES LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
    PASS_REGULAR_EXPRESSION "${SPAMGUV_GEOM_${scene}}.*There are no unused options")
endforeach()

# composition scenes: a short stretch of each on 1 and 2 ranks
foreach(scene smooth-static-ch smooth-static-ch-noise pfhub1a-noise nucleation smooth-static-lg rough-static-ch rough-static-lg flat-spinodal smooth-dent-ch smooth-dent-lg)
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

# PFHub benchmark 1 at the scenes' defaults on two ranks against the independent references of
# docs/data (tools/pfhub1a_spectral.py, tools/pfhub1d_spectral.py): F within 1% at t = 100 and 1000, no
# energy rise, composition drift below 1e-12; to t = 1e4 (minutes) in the label "benchmark", not in CI
function(spamguv_pfhub scene tmax times labels)
  set(csv ${CMAKE_CURRENT_BINARY_DIR}/${scene}_${tmax}.csv)
  add_test(NAME ${scene}_run_${tmax} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:spamguv>
    -scene ${scene} -ts_max_time ${tmax} -mon_progress 0 -mon_file ${csv} -options_left)
  add_test(NAME ${scene}_reference_${tmax} COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/pfhub_compare.py ${csv}
    ${CMAKE_SOURCE_DIR}/docs/data/${scene}_reference.txt --times ${times} --tol 0.01 --drift 1e-12)
  set_tests_properties(${scene}_run_${tmax} PROPERTIES LABELS "${labels}" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
    FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "reached t = ${tmax}\\. us \\(CONVERGED_TIME\\)"
    FIXTURES_SETUP ${scene}_${tmax})
  set_tests_properties(${scene}_reference_${tmax} PROPERTIES LABELS "${labels}" FIXTURES_REQUIRED ${scene}_${tmax}
    PASS_REGULAR_EXPRESSION "PASS")
endfunction()
# The CH solver's iteration bounds (docs/theory.md 7.3): PFHub 1(d) (the Hessian preconditioner)
# at three N (sigma as 1/sqrt(N)) on one rank and at one N on two, each to t = 3000 us, where dt
# runs from 1e-3 to above 10 us; N = 2562 on one and two ranks to t = 1e6, where dt reaches 1e5;
# the factored preconditioner at N = 10242 to t = 3000, and the Hessian one on the multigrid
# hierarchy (its defaults; the PFHub scenes take options/parts/ch-hessian-ilu.opts) at N = 10242
# on two ranks. In every decade of dt at most 4 Newton
# iterations per step and 15 GMRES iterations per Newton iteration
# (tools/check_solver_bound.py). It asserts the bounds, not the counts.
set(bound_csvs)
foreach(case "2562;10;1;3000;hessian" "10242;5;1;3000;hessian" "40962;2.5;1;3000;hessian"
             "10242;5;2;3000;hessian" "2562;10;1;1000000;hessian" "2562;10;2;1000000;hessian"
             "10242;5;1;3000;factored" "10242;5;2;3000;hierarchy")
  list(GET case 0 n)
  list(GET case 1 sigma)
  list(GET case 2 np)
  list(GET case 3 tmax)
  list(GET case 4 pc)
  set(pc_options -comp_ch_pc ${pc})
  if(pc STREQUAL "hierarchy") # the Hessian preconditioner's defaults, which the scene replaces
    set(pc_options -comp_ch_pc hessian -ch_hessian_hierarchy true -ch_hessian_definite true)
  endif()
  set(name ${n}_np${np}_${tmax}_${pc})
  set(csv ${CMAKE_CURRENT_BINARY_DIR}/ch_bound_${name}.csv)
  list(APPEND bound_csvs ${csv})
  add_test(NAME ch_solver_bound_run_${name} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} $<TARGET_FILE:spamguv>
    -scene pfhub1d -geom_n ${n} -spam_sigma ${sigma} -ts_time_span 0,1,5,10,20,50,100,200,500,1000,2000,5000,10000,20000,50000,100000,200000,500000,1000000
    -ts_max_time ${tmax}
    ${pc_options} -mon_progress 0 -mon_file ${csv} -options_left)
  set_tests_properties(ch_solver_bound_run_${name} PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
    FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "reached t = [^ ]+ us \\(CONVERGED_TIME\\)"
    FIXTURES_SETUP ch_solver_bound)
endforeach()
add_test(NAME ch_solver_bound COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/check_solver_bound.py --min-decades 5 ${bound_csvs})
set_tests_properties(ch_solver_bound PROPERTIES LABELS "regression" FIXTURES_REQUIRED ch_solver_bound PASS_REGULAR_EXPRESSION "PASS"
  FAIL_REGULAR_EXPRESSION "FAIL")
# Through spinodal growth: smooth-static-ch on the cotangent Laplacian with the Hessian
# preconditioner (N = 16000, to t = 20 us), where the noise decays and the domains grow from a
# near-uniform state in steps of up to 3 us. In every decade of dt at most 4 Newton iterations
# per step and 15 GMRES iterations per Newton iteration. When Newton's iterates were bounded
# inside the physical range, the same particles were clipped at every iterate and stages ran to
# -snes_max_it (docs/performance.md).
# (with the defaults, on the multigrid hierarchy, on one and two ranks, and with
# options/parts/ch-hessian-ilu.opts)
set(spinodal_csvs)
foreach(variant "default" "default_np2" "ilu")
  set(csv ${CMAKE_CURRENT_BINARY_DIR}/ch_spinodal_bound_${variant}.csv)
  list(APPEND spinodal_csvs ${csv})
  set(extra -comp_ch_pc hessian)
  set(launch)
  if(variant STREQUAL "ilu")
    list(APPEND extra -options_file ${CMAKE_SOURCE_DIR}/options/parts/ch-hessian-ilu.opts)
  endif()
  if(variant MATCHES "np2")
    set(launch ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2)
  endif()
  add_test(NAME ch_spinodal_bound_run_${variant} COMMAND ${launch} $<TARGET_FILE:spamguv> -scene smooth-static-ch
    -geom_n 16000 -spam_sigma 0.499379 -geom_surface raw -geom_jitter 0.5 -curv_estimator quadric
    -spam_laplacian cotangent ${extra} -ts_max_time 20 -mon_progress 0 -mon_file ${csv} -options_left)
  set_tests_properties(ch_spinodal_bound_run_${variant} PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
    FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "reached t = 20\\. us \\(CONVERGED_TIME\\)"
    FIXTURES_SETUP ch_spinodal_bound)
endforeach()
add_test(NAME ch_spinodal_bound COMMAND /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/check_solver_bound.py --min-decades 5
  ${spinodal_csvs})
set_tests_properties(ch_spinodal_bound PROPERTIES LABELS "regression" FIXTURES_REQUIRED ch_spinodal_bound
  PASS_REGULAR_EXPRESSION "PASS" FAIL_REGULAR_EXPRESSION "FAIL")
# The shell CH preconditioner is made once per stage (a lag beyond -snes_max_it), and
# -snes_lag_preconditioner 1 makes it at every Newton iteration again (docs/theory.md 7.3)
foreach(variant "once_per_stage" "every_iteration")
  set(extra)
  if(variant STREQUAL "every_iteration")
    set(extra -snes_lag_preconditioner 1)
  endif()
  add_test(NAME ch_pc_${variant} COMMAND $<TARGET_FILE:spamguv> -scene pfhub1d -geom_n 2562 -spam_sigma 10
    -ts_max_time 2 -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/ch_pc_${variant}.csv -snes_view ${extra} -options_left)
  set_tests_properties(ch_pc_${variant} PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}")
endforeach()
set_tests_properties(ch_pc_once_per_stage PROPERTIES FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}"
  PASS_REGULAR_EXPRESSION "Preconditioned is rebuilt every [0-9]+ new Jacobians")
set_tests_properties(ch_pc_every_iteration PROPERTIES
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL};rebuilt every [0-9]+ new Jacobians"
  PASS_REGULAR_EXPRESSION "reached t = 2\\. us \\(CONVERGED_TIME\\)")
# The stabilised IMEX splitting (docs/theory.md 7.3): adaptive ARK IMEX on smooth-static-ch over
# 10 us never raises the free energy between accepted steps (unstabilised it did, 35 times)
add_test(NAME imex_stabilised_energy COMMAND $<TARGET_FILE:spamguv> -scene smooth-static-ch -ts_type arkimex -ts_max_time 10
  -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/imex_stabilised.csv -options_left)
set_tests_properties(imex_stabilised_energy PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL};free-energy increases between accepted steps: [1-9]"
  PASS_REGULAR_EXPRESSION "reached t = 10\\. us \\(CONVERGED_TIME\\)")
# (scene runs that run at the same time as others in this directory each name their own
# -mon_file: the default spamguv_monitor.csv.partial would be shared, and one run's rename fails)
# a CH run on an operator that is not self-adjoint in the particle weights says so at start-up
add_test(NAME ch_not_energy_stable_note COMMAND $<TARGET_FILE:spamguv> -scene smooth-static-ch -geom_radius 5 -ts_max_time 0.1
  -spam_laplacian corrected -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/ch_not_energy_stable_note.csv -options_left)
set_tests_properties(ch_not_energy_stable_note PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "the corrected Laplacian is not self-adjoint")

# a restart inside a scene's time span continues from its own time to the span's next entries
set(SPAMGUV_PFHUB_SMALL -scene pfhub1a -geom_n 2500 -spam_sigma 6 -mon_progress 0)
add_test(NAME pfhub1a_span_checkpoint COMMAND $<TARGET_FILE:spamguv> ${SPAMGUV_PFHUB_SMALL} -ts_max_time 20
  -checkpoint_file ${CMAKE_CURRENT_BINARY_DIR}/pfhub1a_span.h5 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/pfhub1a_span.csv -options_left)
add_test(NAME pfhub1a_span_restart COMMAND $<TARGET_FILE:spamguv> ${SPAMGUV_PFHUB_SMALL} -ts_max_time 100
  -restart ${CMAKE_CURRENT_BINARY_DIR}/pfhub1a_span.h5 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/pfhub1a_span.csv -options_left)
set_tests_properties(pfhub1a_span_checkpoint PROPERTIES FIXTURES_SETUP pfhub1a_span)
set_tests_properties(pfhub1a_span_restart PROPERTIES FIXTURES_REQUIRED pfhub1a_span)
set_tests_properties(pfhub1a_span_checkpoint pfhub1a_span_restart PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "reached t = [0-9]+\\. us \\(CONVERGED_TIME\\)")
# the vesicle cache through whole runs: a run on one rank anneals, stores the vesicle and writes
# a checkpoint; a restart on two ranks reads the vesicle from the cache, and the restart's check
# of the positions' checksum passes only if the particles read are bitwise those annealed
set(SPAMGUV_CACHE_RUN -scene smooth-static-ch -geom_radius 5 -mon_progress 0 -geom_cache ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache)
add_test(NAME vesicle_cache_clean COMMAND ${CMAKE_COMMAND} -E rm -rf ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache)
add_test(NAME vesicle_cache_cold COMMAND $<TARGET_FILE:spamguv> ${SPAMGUV_CACHE_RUN} -ts_max_time 1
  -checkpoint_file ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache_ck.h5 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache.csv -info :sys -options_left)
add_test(NAME vesicle_cache_warm_np2 COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} 2 $<TARGET_FILE:spamguv>
  ${SPAMGUV_CACHE_RUN} -ts_max_time 2 -restart ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache_ck.h5 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/vesicle_cache.csv -info :sys -options_left)
set_tests_properties(vesicle_cache_clean PROPERTIES FIXTURES_SETUP vesicle_cache_clean)
set_tests_properties(vesicle_cache_cold PROPERTIES FIXTURES_REQUIRED vesicle_cache_clean FIXTURES_SETUP vesicle_cache
  PASS_REGULAR_EXPRESSION "Vesicle cache: wrote")
set_tests_properties(vesicle_cache_warm_np2 PROPERTIES FIXTURES_REQUIRED vesicle_cache PASS_REGULAR_EXPRESSION "Vesicle cache: read")
set_tests_properties(vesicle_cache_clean vesicle_cache_cold vesicle_cache_warm_np2 PROPERTIES LABELS "regression;mpi")
set_tests_properties(vesicle_cache_cold vesicle_cache_warm_np2 PROPERTIES ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}|PETSC ERROR|annealing again|not stored")
spamguv_pfhub(pfhub1a 1000 100,1000 "regression;mpi")
spamguv_pfhub(pfhub1d 1000 100,1000 "regression;mpi")
spamguv_pfhub(pfhub1a 10000 100,1000,10000 "expensive;benchmark")
spamguv_pfhub(pfhub1d 10000 100,1000,10000 "expensive;benchmark")

# determinism: a run repeated gives bitwise the same phi; 1 and 2 ranks of every composition scene
# agree to solver tolerance (the scene runs above write the monitor files)
set(SPAMGUV_DETERMINISM ${CMAKE_CURRENT_SOURCE_DIR}/robustness/determinism.py)
add_test(NAME determinism_repeat COMMAND /usr/bin/python3 ${SPAMGUV_DETERMINISM} repeat $<TARGET_FILE:spamguv>
  ${CMAKE_CURRENT_BINARY_DIR}/determinism -scene smooth-static-ch -geom_radius 5 -ts_max_time 2 -mon_progress 0)
set_tests_properties(determinism_repeat PROPERTIES LABELS "regression" PASS_REGULAR_EXPRESSION "PASS")
# (the thermal noise's deviates are keyed by global particle or edge indices, so the noise scenes
# agree too)
foreach(scene smooth-static-ch smooth-static-lg rough-static-ch rough-static-lg flat-spinodal smooth-dent-ch smooth-dent-lg
        smooth-static-ch-noise pfhub1a-noise nucleation)
  set(kind "")
  if(scene MATCHES "-ch$|spinodal|noise|nucleation")
    set(kind conserved)
  endif()
  add_test(NAME determinism_ranks_${scene} COMMAND /usr/bin/python3 ${SPAMGUV_DETERMINISM} ranks
    ${CMAKE_CURRENT_BINARY_DIR}/${scene}_np1.csv ${CMAKE_CURRENT_BINARY_DIR}/${scene}_np2.csv ${kind})
  set_tests_properties(scene_${scene}_np1 scene_${scene}_np2 PROPERTIES FIXTURES_SETUP monitor_${scene})
  set_tests_properties(determinism_ranks_${scene} PROPERTIES LABELS "mpi" FIXTURES_REQUIRED monitor_${scene}
    PASS_REGULAR_EXPRESSION "PASS")
endforeach()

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
spamguv_bad_input(unknown_order "Unknown value 'hilbert' for option -geom_order; known values: lattice, bands" -geom_order hilbert)
spamguv_bad_input(bands_on_patch "Option -geom_order bands applies to closed shapes" -scene patch -geom_order bands)
spamguv_bad_input(band_rows_zero "Option -geom_band_rows = 0 is out of range: allowed \\[0.25, 1000\\]" -geom_order bands -geom_band_rows 0)
spamguv_bad_input(bench_mat_type "Unknown value 'csr' for option -bench_mat_type; known values: aij, sell" -study bench -bench_mat_type sell,csr)
spamguv_bad_input(cache_not_a_directory "Option -geom_cache = [^ ]*/README.md is not a directory; allowed: a directory \\(made when missing\\) or none"
  -geom_cache ${CMAKE_SOURCE_DIR}/README.md)
spamguv_bad_input(cache_empty "Option -geom_cache has an empty value; allowed: a directory \\(made when missing\\) or none" -geom_cache "")
spamguv_bad_input(axes_count "Option -geom_axes needs exactly 3 values" -geom_shape ellipsoid -geom_axes 1,2)
spamguv_bad_input(degree_range "Option -spam_corrected_degree = 7 is out of range" -spam_corrected_degree 7)
spamguv_bad_input(corrected_too_few "The corrected operator of degree 4 needs at least 16 neighbours" -spam_laplacian corrected -spam_corrected_neighbours 8)
spamguv_bad_input(constraint_tol "Option -geom_constraint_tol = 2 is out of range" -geom_constraint_tol 2)
spamguv_bad_input(patch_small "Option -geom_patch_side = 5 is out of range: allowed \\[8, inf\\)" -scene patch -geom_patch_side 5)
spamguv_bad_input(unknown_ts_type "Unknown TS type: nosuch" -scene smooth-static-ch -ts_type nosuch)
spamguv_bad_input(unknown_potential "Unknown value 'sextic' for option -fe_potential; known values: landau, quartic" -scene smooth-static-ch -fe_potential sextic)
spamguv_bad_input(n_not_above_m "Options -fe_n = 2 and -fe_m = 2 need n > m" -scene smooth-static-ch -fe_n 2)
spamguv_bad_input(negative_mobility "Option -comp_mobility = -1 is out of range" -scene smooth-static-ch -comp_mobility -1)
spamguv_bad_input(bool_value "Unknown value 'maybe' for option -out_overwrite; allowed: true or false"
  -scene smooth-static-ch -out_file ${CMAKE_CURRENT_BINARY_DIR}/bad_bool.h5 -out_overwrite maybe)
spamguv_bad_input(bool_value_ch "Unknown value 'maybe' for option -ch_hessian_spectral; allowed: true or false" -scene smooth-static-ch -comp_ch_pc hessian -spam_laplacian cotangent -ch_hessian_spectral maybe)
spamguv_bad_input(bad_expression "Option -init_expression 'z \\+\\* 2' does not parse" -scene smooth-static-ch -init_type expression -init_expression "z +* 2")
spamguv_bad_input(missing_init_file "Option -init_file: cannot read /nonexistent/phi.h5" -scene smooth-static-ch -init_type file -init_file /nonexistent/phi.h5)
spamguv_bad_input(implicit_with_explicit_type "-ts_type rk cannot step -comp_formulation implicit" -scene smooth-static-ch -comp_formulation implicit -ts_type rk)
spamguv_bad_input(ts_type_other_form "-ts_type alpha2 is refused: a scheme for second-order systems" -scene smooth-static-ch -ts_type alpha2)
spamguv_bad_input(ts_type_no_end_time "-ts_type eimex is refused: with an IFunction: it does not keep to the given steps and end time" -scene smooth-static-ch -ts_type eimex)
spamguv_bad_input(ts_type_needs_assembled "-ts_type irk needs an assembled Jacobian" -scene smooth-static-ch -ts_type irk)
spamguv_bad_input(ts_type_no_error_estimate "-ts_type rk gives -ts_adapt_type basic no error estimate" -scene smooth-static-ch -ts_type rk -ts_rk_type 4)
spamguv_bad_input(ts_type_unknown "-ts_type nosuch is refused" -scene smooth-static-ch -ts_type nosuch)
spamguv_bad_input(range_margin_nan "-comp_range_margin" -scene smooth-static-ch -comp_range_margin nan)
spamguv_bad_input(imex_split_unknown "Unknown value 'exact' for option -comp_imex_split; known values: linearised, stabilised" -scene smooth-static-ch -comp_imex_split exact)
spamguv_bad_input(unknown_dynamics "Unknown value 'ginzburg' for option -comp_dynamics" -scene smooth-static-ch -comp_dynamics ginzburg)
spamguv_bad_input(unknown_scheme "Option -wp_schemes: unknown scheme 'nosuch' in 'nosuch:1e-3'; known: beuler" -study workprecision -wp_schemes nosuch:1e-3)
spamguv_bad_input(scheme_without_value "Option -wp_schemes: scheme 'bdf' needs NAME\\[/TYPE\\]:TOL" -study workprecision -wp_schemes bdf)
spamguv_bad_input(scheme_bad_value "Option -tc_ref: '-1' in scheme 'bdf:-1' is not a positive number" -study temporal -tc_ref bdf:-1)
spamguv_bad_input(study_not_composition "-study stiffness needs a composition scene" -study stiffness -scene vesicle)
spamguv_bad_input(stiff_steps "Option -stiff_steps = 2 is out of range" -study stiffness -stiff_steps 2)
spamguv_bad_input(blowup_negative "Option -mon_blowup = -1 is out of range" -scene smooth-static-ch -mon_blowup -1)
spamguv_bad_input(mem_eps_zero "Option -mem_eps = 0 is out of range" -scene smooth-dent-ch -mem_eps 0)
spamguv_bad_input(mem_eps_negative "Option -mem_eps = -10 is out of range" -scene smooth-dent-ch -mem_eps -10)
spamguv_bad_input(mem_damping_negative "Option -mem_damping = -0.1 is out of range" -scene smooth-dent-ch -mem_damping -0.1)
spamguv_bad_input(mem_cfl_unstable "Option -mem_cfl = 0.8 is out of range: allowed \\(0, 0.5\\]" -scene smooth-dent-ch -mem_cfl 0.8)
spamguv_bad_input(probe_too_deep "Option -probe_depth = 13 is out of range" -scene smooth-dent-ch -probe_depth 13)
spamguv_bad_input(probe_tip_wider "Option -probe_tip_radius = 4 is out of range" -scene smooth-dent-ch -probe_tip_radius 4)
spamguv_bad_input(forced_substep_unstable "Option -mem_substeps = 1 gives a substep of 1\\.? us, above the stable limit" -scene smooth-dent-ch -mem_substeps 1)
spamguv_bad_input(unknown_splitting "Unknown value 'yoshida' for option -couple_splitting" -scene smooth-dent-ch -couple_splitting yoshida)
spamguv_bad_input(scene_dir_missing "Cannot open options file /nonexistent/vesicle.opts" -scene_dir /nonexistent)
set(SPAMGUV_TEST_DATA ${CMAKE_CURRENT_SOURCE_DIR}/data)
spamguv_bad_input(options_file_empty "opts_empty/vesicle.opts: no options in the file \\(empty options file\\)" -scene_dir ${SPAMGUV_TEST_DATA}/opts_empty)
spamguv_bad_input(options_file_binary "opts_binary/vesicle.opts:1: not a text options file \\(byte 0x89\\)" -scene_dir ${SPAMGUV_TEST_DATA}/opts_binary)
spamguv_bad_input(options_file_bad_line "opts_badline/vesicle.opts:2: expected '-option \\[value\\]' or 'include FILE', got 'geom_rho_star'" -scene_dir ${SPAMGUV_TEST_DATA}/opts_badline)
spamguv_bad_input(options_file_cycle "include depth above 16 \\(include cycle\\?\\)" -scene_dir ${SPAMGUV_TEST_DATA}/opts_cycle)
spamguv_bad_input(options_file_bad_include "opts_badinclude/vesicle.opts:1: expected 'include FILE'" -scene_dir ${SPAMGUV_TEST_DATA}/opts_badinclude)
spamguv_bad_input(sigma_nan "Option -spam_sigma = nan is out of range" -spam_sigma nan)
spamguv_bad_input(integer_option_real "Input string 1e3 has no integer value" -geom_n 1e3)
spamguv_bad_input(max_time_negative "Option -ts_max_time = -5 is out of range: allowed \\(0, inf\\) us" -scene smooth-static-ch -ts_max_time -5)
spamguv_bad_input(dt_negative "Option -ts_dt = -1 is out of range: allowed \\(0, 700\\]" -scene smooth-static-ch -ts_dt -1)
spamguv_bad_input(dt_above_max_time "Option -ts_dt = 800 is out of range: allowed \\(0, 700\\]" -scene smooth-static-ch -ts_dt 800)
spamguv_bad_input(rtol_negative "Option -ts_rtol = -0.1 is out of range" -scene smooth-static-ch -ts_rtol -0.1)
spamguv_bad_input(newton_tol_range "Option -comp_newton_tol = 2 is out of range: allowed \\[0, 1\\]" -scene smooth-static-ch -comp_newton_tol 2)
spamguv_bad_input(newton_bound_nan "Option -comp_newton_bound = nan is out of range" -scene smooth-static-ch -comp_newton_bound nan)
spamguv_bad_input(newton_bound_its_negative "Option -comp_newton_bound_its = -1 is out of range: allowed \\[0, 1000\\]" -scene smooth-static-ch -comp_newton_bound_its -1)
spamguv_bad_input(gamma_zero "Option -comp_gamma = 0 is out of range: allowed \\(0, inf\\) um\\^2/us" -scene smooth-static-lg -comp_gamma 0)
spamguv_bad_input(stat_gain_negative "Option -comp_stat_gain = -1 is out of range" -scene smooth-static-lg -comp_stat feedback -comp_stat_gain -1)
spamguv_bad_input(well_depth_negative "Option -fe_a = -1 is out of range" -scene smooth-static-ch -fe_a -1)
spamguv_bad_input(noise_amplitude_negative "Option -init_amplitude = -1 is out of range" -scene smooth-static-ch -init_type noise -init_amplitude -1)
spamguv_bad_input(noise_kT_negative "Option -comp_noise_kT = -1 is out of range: allowed \\[0, inf\\)" -scene nucleation -comp_noise_kT -1)
spamguv_bad_input(noise_needs_fixed_steps "-comp_noise_kT > 0 needs fixed steps: -ts_adapt_type none" -scene nucleation -ts_adapt_type basic)
spamguv_bad_input(noise_needs_one_stage_type "-comp_noise_kT > 0 needs -ts_type cn \\(the trapezoidal rule\\), theta or beuler" -scene nucleation -ts_type bdf)
spamguv_bad_input(noise_needs_symmetric_laplacian "-comp_noise_kT with Cahn-Hilliard dynamics needs a W-symmetric Laplacian" -scene smooth-static-ch-noise -spam_laplacian seed)
spamguv_bad_input(correlation_length_negative "Option -init_correlation_length = -1 is out of range: allowed \\[0, inf\\) um" -scene smooth-static-ch -init_correlation_length -1)
spamguv_bad_input(monitor_every_zero "Option -mon_every = 0 is out of range: allowed \\[1, 2147483647\\]" -scene smooth-static-ch -mon_every 0)
spamguv_bad_input(dt_min_negative "Option -comp_dt_min = -1 is out of range: allowed \\[0, inf\\) us" -scene smooth-static-ch -comp_dt_min -1)
spamguv_bad_input(fault_time_negative "Option -test_fault_nan_time = -1 is out of range: allowed \\[0, inf\\) us \\(or inf: none\\)" -scene smooth-static-ch -test_fault_nan_time -1)
spamguv_bad_input(amg_above_negative "Option -ch_factor_amg_above = -1 is out of range: allowed \\[0, inf\\]" -scene smooth-static-ch -ch_factor_amg_above -1)
spamguv_bad_input(imex_stab_nan "Option -comp_imex_stab = nan is out of range" -scene smooth-static-ch -comp_imex_stab nan)
spamguv_bad_input(unknown_ch_pc "Unknown value 'jacobi' for option -comp_ch_pc; known values: mixed, factored, assembled" -scene smooth-static-ch -comp_ch_pc jacobi)

spamguv_bad_input(out_interval_zero "Option -out_interval = 0 is out of range" -scene smooth-static-ch -geom_radius 5 -out_interval 0)
spamguv_bad_input(checkpoint_interval_negative "Option -checkpoint_interval = -1 is out of range" -scene smooth-static-ch -geom_radius 5 -checkpoint_interval -1)
spamguv_bad_input(out_dir_missing "Option -out_file: cannot write /nonexistent/dir/run.h5" -scene smooth-static-ch -geom_radius 5 -out_file /nonexistent/dir/run.h5)
spamguv_bad_input(checkpoint_dir_missing "Option -checkpoint_file: cannot write /nonexistent/dir/ck.h5.tmp" -scene smooth-static-ch -geom_radius 5 -checkpoint_file /nonexistent/dir/ck.h5)
spamguv_bad_input(restart_missing "Option -restart: cannot read /nonexistent/ck.h5" -scene smooth-static-ch -geom_radius 5 -restart /nonexistent/ck.h5)
# one format over the tree (.clang-format, 100 columns), no source file over 700 lines, the
# layers kept (tools/check_layers.py) and option help in one line with its unit
# (tools/check_option_help.py, the script's last check)
add_test(NAME format COMMAND ${CMAKE_SOURCE_DIR}/tools/check_format.sh)
set_tests_properties(format PROPERTIES LABELS "unit" PASS_REGULAR_EXPRESSION "numeric ones end with a unit")
# what a user meets (docs/architecture.md, "Errors and warnings"): a vesicle whose kernel operators
# would have an isolated particle, a value PETSc cannot parse (named by its option), and the full
# traceback only on request
spamguv_bad_input(isolated_particle "A particle has 0 neighbours within -spam_sigma 1. um; -spam_laplacian seed needs at least 1"
  -scene vesicle -geom_n 12)
spamguv_bad_input(parse_names_option "Option -ts_max_time: Input string 1x has no" -scene smooth-static-ch -ts_max_time 1x)
add_test(NAME debug_errors_traceback COMMAND ${SPAMGUV_EXPECT_FAIL} "PETSC ERROR: #1 CheckRange"
  $<TARGET_FILE:spamguv> -spam_sigma 0 -debug_errors)
set_tests_properties(debug_errors_traceback PROPERTIES LABELS "unit" ENVIRONMENT "${SPAMGUV_TEST_ENV};SPAMGUV_TRACEBACK_OK=1")
# options that a run does not use are named with what reads them; a sphere runs without the
# patch's option and the header says what the run solves
add_test(NAME unused_option_named COMMAND $<TARGET_FILE:spamguv> -scene smooth-static-ch -geom_radius 5 -ts_max_time 0.1
  -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/unused_option_named.csv -geom_patch_side 3 -fe_rho_s 4 -comp_gamma 2 -no_such_option 1)
set_tests_properties(unused_option_named PROPERTIES LABELS "unit" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  PASS_REGULAR_EXPRESSION "option -geom_patch_side was given but not used: only the flat patch reads it.*-fe_rho_s was given but not used: only the quartic potential.*-comp_gamma was given but not used: only Landau-Ginzburg.*-no_such_option was given but not used: no part of spamguv reads it")
add_test(NAME sphere_r100_header COMMAND $<TARGET_FILE:spamguv> -scene smooth-static-ch -geom_radius 100 -geom_n 10242
  -spam_sigma 4.954 -fe_coupling none -ts_max_time 1 -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/sphere_r100_header.csv)
set_tests_properties(sphere_r100_header PROPERTIES LABELS "unit" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
  FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL};error"
  PASS_REGULAR_EXPRESSION "Cahn-Hilliard \\(M\\* = [0-9.]+\\), Landau potential a\\* = 0.2, n = 10, m = 2, kappa = 1, no curvature coupling, to t = 1 us")
spamguv_bad_input(restart_text "Option -restart [^ ]*/README.md: not an HDF5 file" -scene smooth-static-ch -geom_radius 5 -restart ${CMAKE_SOURCE_DIR}/README.md)

# Reference-state regression (label "reference"; after libCEED's -compare_final_state_filename):
# short runs whose final phi and free energy F must match the HDF5 references in tests/reference/
# (docs/architecture.md, Tests), a moving membrane among them, and on 2 ranks against the same
# 1-rank references (the particles' global order is the same on any number of ranks). Each
# reference was written by the program on purpose, from the source directory, with
#   build/spamguv -scene SCENE -geom_radius 5 -ts_max_time 5 -ts_rtol 1e-5 -ts_atol 1e-5
#     -mon_progress 0 -mon_file "" -compare_final_state tests/reference/SCENE.h5 -compare_final_state_write
# (N = 628; the file's root attribute "options" keeps the whole command). To be remade only for a
# deliberate change of behaviour, saying why in the commit.
# Tolerance: 1e-5 relative, for phi (2-norm) and for F. Measured at these settings (one machine):
# numerical changes that leave the model as it is (2 ranks, i.e. another preconditioner and
# reduction order; -ts_rtol or -ts_atol changed by 0.1%; -ts_dt by 1%; -ksp_rtol 1e-11;
# -comp_newton_tol 0.09) moved phi by at most 3.5e-7 and F by at most 5.5e-8, 30 times below it.
# Round-off alone is far smaller: a clang++ 14 build gave bitwise the states of g++ 12, and
# -march=native (FMA contractions) moved phi by 5e-14 with the same steps; another compiler or BLAS
# could at worst change the adaptive step sequence, as the changes above did. A change of
# behaviour moves them far more: -fe_lambda 7.99 for 8 (0.125%) by 7e-4 to 9e-4 in phi and 1.7e-3
# to 1.9e-3 in F, 70 times above it; 1% in -fe_lambda, -fe_a or -fe_kappa by 6e-3 to 9e-3 in phi. The runs take -ts_rtol 1e-5 rather than the scenes' 1e-3, at which the
# same numerical changes reached 3.2e-5 in phi (one more rejected step), too near a real change.
set(SPAMGUV_REFERENCE_RUN -geom_radius 5 -ts_max_time 5 -ts_rtol 1e-5 -ts_atol 1e-5 -mon_progress 0)
set(SPAMGUV_REFERENCE_RTOL 1e-5)
set(SPAMGUV_REFERENCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/reference)
# spamguv_reference(SCENE NP [SUFFIX OPTION...]): a variant with a suffix runs with the options
# after it against the same reference (numerical changes that must keep the answer)
function(spamguv_reference scene np)
  set(name final_state_${scene}_np${np})
  set(extra ${ARGN})
  if(extra)
    list(POP_FRONT extra suffix)
    set(name ${name}_${suffix})
  endif()
  set(cmd $<TARGET_FILE:spamguv>)
  set(labels reference)
  if(np GREATER 1)
    set(cmd ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np} ${cmd})
    set(labels "reference;mpi")
  endif()
  add_test(NAME ${name} COMMAND ${cmd} -scene ${scene} ${SPAMGUV_REFERENCE_RUN} -mon_file ${CMAKE_CURRENT_BINARY_DIR}/${name}.csv
    -compare_final_state ${SPAMGUV_REFERENCE_DIR}/${scene}.h5 -compare_final_state_rtol ${SPAMGUV_REFERENCE_RTOL} ${extra} -options_left)
  # the pass line is printed only within the tolerance (ctest ignores the exit code under a
  # PASS_REGULAR_EXPRESSION; a mismatch prints the error instead)
  set_tests_properties(${name} PROPERTIES LABELS "${labels}" ENVIRONMENT "${SPAMGUV_TEST_ENV}"
    FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}" PASS_REGULAR_EXPRESSION "within -compare_final_state_rtol 1e-05")
endfunction()
spamguv_reference(smooth-static-ch 1)
spamguv_reference(smooth-static-ch 2)
spamguv_reference(smooth-static-lg 1)
spamguv_reference(smooth-dent-ch 1)
spamguv_reference(smooth-dent-ch 2)
# the Hessian CH preconditioner gives the same answer (measured: phi within 1.4e-7 and 1.8e-7)
spamguv_reference(smooth-static-ch 1 hessian -comp_ch_pc hessian)
spamguv_reference(smooth-dent-ch 2 hessian -comp_ch_pc hessian)
# the comparison bites: the smallest behaviour change measured above (-fe_lambda 7.99) fails
add_test(NAME final_state_smooth-static-ch_changed COMMAND ${SPAMGUV_EXPECT_FAIL}
  "Option -compare_final_state [^ ]*/smooth-static-ch.h5: the final state differs from the reference beyond -compare_final_state_rtol 1e-05: phi by [0-9.]+e-0[34]"
  $<TARGET_FILE:spamguv> -scene smooth-static-ch ${SPAMGUV_REFERENCE_RUN} -mon_file ${CMAKE_CURRENT_BINARY_DIR}/final_state_changed.csv
  -compare_final_state ${SPAMGUV_REFERENCE_DIR}/smooth-static-ch.h5 -compare_final_state_rtol ${SPAMGUV_REFERENCE_RTOL} -fe_lambda 7.99)
set_tests_properties(final_state_smooth-static-ch_changed PROPERTIES LABELS "reference" ENVIRONMENT "${SPAMGUV_TEST_ENV}")
# references that cannot serve, each named with the option: missing (refused before the run), not
# HDF5, phi of another vesicle (628 values against 905 particles), the write without a file
spamguv_bad_input(compare_missing "Option -compare_final_state /nonexistent/ref.h5: cannot read the reference"
  -scene smooth-static-ch -geom_radius 5 -compare_final_state /nonexistent/ref.h5)
spamguv_bad_input(compare_not_hdf5 "Option -compare_final_state [^ ]*/README.md: not an HDF5 file"
  -scene smooth-static-ch -geom_radius 5 -compare_final_state ${CMAKE_SOURCE_DIR}/README.md)
spamguv_bad_input(compare_other_vesicle "the reference holds 628 values of phi, this run has 905 particles: the geometry options"
  -scene smooth-static-ch -geom_radius 6 -ts_max_time 1 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/final_state_other.csv
  -compare_final_state ${SPAMGUV_REFERENCE_DIR}/smooth-static-ch.h5)
spamguv_bad_input(compare_write_no_file "Option -compare_final_state_write needs -compare_final_state FILE"
  -scene smooth-static-ch -geom_radius 5 -compare_final_state_write)
set_tests_properties(bad_compare_missing bad_compare_not_hdf5 bad_compare_other_vesicle bad_compare_write_no_file
  PROPERTIES LABELS "unit;bad-input;reference")

spamguv_gtest(dynamics_tests regression regression/test_dynamics.cpp)

# output series, XDMF index and checkpoint/restart through whole runs (Debian's python3 with h5py)
set(SPAMGUV_PYTHON /usr/bin/python3 CACHE FILEPATH "Python with h5py, numpy, scipy and matplotlib for the output tests")
execute_process(COMMAND ${SPAMGUV_PYTHON} -c "import h5py, numpy, scipy, matplotlib" RESULT_VARIABLE SPAMGUV_NO_H5PY OUTPUT_QUIET ERROR_QUIET)
if(SPAMGUV_NO_H5PY)
  message(WARNING "${SPAMGUV_PYTHON} cannot import h5py, numpy, scipy and matplotlib: the output tests are not registered")
else()
  set(SPAMGUV_OUTPUT_DRIVER ${CMAKE_CURRENT_SOURCE_DIR}/output/output_driver.py)
  foreach(case xdmf ranks kill bdf failed-write nan disk-full files lapview times)
    add_test(NAME output_${case} COMMAND ${SPAMGUV_PYTHON} ${SPAMGUV_OUTPUT_DRIVER} ${case} $<TARGET_FILE:spamguv>
      ${CMAKE_CURRENT_BINARY_DIR}/output_${case} ${MPIEXEC_EXECUTABLE})
    set_tests_properties(output_${case} PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}" PASS_REGULAR_EXPRESSION "PASS")
  endforeach()
  set_tests_properties(output_ranks output_lapview PROPERTIES LABELS "mpi")
  set_tests_properties(output_files PROPERTIES LABELS "unit;bad-input" FIXTURES_SETUP restart_files)
  set(files ${CMAKE_CURRENT_BINARY_DIR}/output_files)
  spamguv_bad_input(restart_truncated "Option -restart [^ ]*/truncated.h5: the HDF5 file cannot be opened \\(truncated or damaged\\)"
    -scene smooth-static-ch -geom_radius 5 -restart ${files}/truncated.h5)
  spamguv_bad_input(restart_nan "Option -restart [^ ]*/nan.h5: the dataset phi has values that are not finite"
    -scene smooth-static-ch -geom_radius 5 -restart ${files}/nan.h5)
  spamguv_bad_input(init_file_nan "Option -init_file [^ ]*/nan.h5: the dataset 'phi' has values that are not finite"
    -scene smooth-static-ch -geom_radius 5 -init_type file -init_file ${files}/nan.h5)
  spamguv_bad_input(restart_foreign "Option -restart [^ ]*/series.h5: not a spamguv checkpoint"
    -scene smooth-static-ch -geom_radius 5 -restart ${files}/series.h5)
  spamguv_bad_input(restart_other_vesicle "the checkpoint holds 628 particles, this run [0-9]+: the geometry options"
    -scene smooth-static-ch -geom_radius 6 -restart ${files}/ck.h5)
  spamguv_bad_input(out_file_exists "Option -out_file [^ ]*/series.h5: the file exists; give -out_overwrite to replace it"
    -scene smooth-static-ch -geom_radius 5 -out_file ${files}/series.h5)
  set_tests_properties(bad_restart_truncated bad_restart_nan bad_init_file_nan bad_restart_foreign bad_restart_other_vesicle bad_out_file_exists
    PROPERTIES FIXTURES_REQUIRED restart_files)
endif()
# ParaView opens the XDMF index as a surface: pvpython (under xvfb-run) reads the triangles of a
# static (2 ranks) and a moving (dented) series with its XDMF reader and renders them coloured by
# phi; skipped where pvpython or xvfb-run is missing (Debian: python3-paraview, xvfb)
add_test(NAME output_paraview COMMAND ${SPAMGUV_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/output/paraview_xdmf.py $<TARGET_FILE:spamguv>
  ${CMAKE_CURRENT_BINARY_DIR}/output_paraview ${MPIEXEC_EXECUTABLE})
set_tests_properties(output_paraview PROPERTIES LABELS "regression;mpi" ENVIRONMENT "${SPAMGUV_TEST_ENV}" SKIP_RETURN_CODE 77
  FAIL_REGULAR_EXPRESSION "FAIL:")
spamguv_gtest(stiff_cases_tests regression regression/test_stiff_cases.cpp)

# the time-integration and stiffness studies on a small vesicle (N = 600): each prints its table,
# a failing scheme is recorded and the study goes on
set(SPAMGUV_SMALL -geom_n 600 -spam_sigma 2.58 -fe_coupling none)
add_test(NAME study_workprecision COMMAND $<TARGET_FILE:spamguv> -study workprecision ${SPAMGUV_SMALL} -ts_max_time 5
  -wp_ref bdf:1e-6 -wp_schemes bdf:1e-3,rk/3bs:1e-3,euler@1 -wp_file ${CMAKE_CURRENT_BINARY_DIR}/wp.csv -options_left)
set_tests_properties(study_workprecision PROPERTIES PASS_REGULAR_EXPRESSION "euler@1 +FAILED .*phi left the physical range")
add_test(NAME study_temporal COMMAND $<TARGET_FILE:spamguv> -study temporal ${SPAMGUV_SMALL} -init_type expression
  -init_expression "0.3*z/12.6" -ts_max_time 1 -tc_dt 0.2,0.1 -tc_schemes beuler,cn -tc_file ${CMAKE_CURRENT_BINARY_DIR}/tc.csv -options_left)
set_tests_properties(study_temporal PROPERTIES PASS_REGULAR_EXPRESSION "cn +2 .* 2\\.0[0-9]")
add_test(NAME study_stiffness COMMAND $<TARGET_FILE:spamguv> -study stiffness ${SPAMGUV_SMALL} -stiff_bisections 4
  -stiff_file ${CMAKE_CURRENT_BINARY_DIR}/stiff.csv -options_left)
set_tests_properties(study_stiffness PROPERTIES PASS_REGULAR_EXPRESSION "CH +-[0-9.]+ .*Table written")
add_test(NAME study_spatial COMMAND $<TARGET_FILE:spamguv> -study spatial -spatial_n 500,1000 -spatial_laplacians brookshaw -spatial_scene_time 1
  -spatial_file ${CMAKE_CURRENT_BINARY_DIR}/spatial.csv -options_left)
set_tests_properties(study_spatial PROPERTIES PASS_REGULAR_EXPRESSION "brookshaw +1000 .*Table written")
add_test(NAME study_bench COMMAND $<TARGET_FILE:spamguv> -study bench -bench_n 3000 -bench_products 10 -bench_triad_n 100000
  -geom_order bands -options_left)
set_tests_properties(study_bench PROPERTIES PASS_REGULAR_EXPRESSION "3000 +corrected +[0-9.]+ +[0-9.]+ +[0-9.]+ +[0-9]+% +[0-9.]+ +[0-9.]+ +[0-9]+%")
# the CH Jacobian of the cotangent Laplacian at a stable uniform state of PFHub 1(d): rightmost
# eigenvalue within 1e-3 of the sphere's l = 1 rate, no spurious growing mode
add_test(NAME study_stiffness_pfhub1d COMMAND $<TARGET_FILE:spamguv> -study stiffness -scene pfhub1d -geom_n 40962 -spam_sigma 2.5
  -stiff_phi 0.3 -stiff_bisections 1
  -stiff_file ${CMAKE_CURRENT_BINARY_DIR}/stiff_pfhub1d.csv -options_left)
set_tests_properties(study_stiffness_pfhub1d PROPERTIES FIXTURES_SETUP stiff_pfhub1d LABELS "regression"
  ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}|linearly unstable|spurious growing")
add_test(NAME study_stiffness_pfhub1d_check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_stiffness.py
  ${CMAKE_CURRENT_BINARY_DIR}/stiff_pfhub1d.csv --tol 1e-3)
set_tests_properties(study_stiffness_pfhub1d_check PROPERTIES LABELS "regression" FIXTURES_REQUIRED stiff_pfhub1d PASS_REGULAR_EXPRESSION "PASS")
# Landau-Ginzburg at the scenes' defaults (exact composition-stat, Newton with the TS-tied test,
# physical-range guard), 20 us: the energy never exceeds its value at t = 1 us, the composition
# drifts by at most 1e-10 of sum |phi0|, phi stays within [-1.35, 1.35] on the static scenes. On
# the dented scenes the coupling's own equilibrium at the dent lies beyond it (phi = -1.48 at
# 20 us, towards -1.499, the outer root of V*'(phi) = -Lambda* H^2 there, docs/scenes.md): their
# bound is the program's physical range without its margin, 1.5.
foreach(scene rough-static-lg smooth-static-lg smooth-dent-lg smooth-dent-lg-l4)
  set(bound 1.35)
  if(scene MATCHES "dent")
    set(bound 1.5)
  endif()
  add_test(NAME lg_physical_${scene} COMMAND $<TARGET_FILE:spamguv> -scene ${scene} -ts_max_time 20 -mon_progress 0
    -mon_file ${CMAKE_CURRENT_BINARY_DIR}/lg_${scene}.csv -options_left)
  set_tests_properties(lg_physical_${scene} PROPERTIES FIXTURES_SETUP lg_${scene} LABELS "regression"
    ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}")
  add_test(NAME lg_physical_${scene}_check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_lg_run.py
    ${CMAKE_CURRENT_BINARY_DIR}/lg_${scene}.csv --phi-bound ${bound})
  set_tests_properties(lg_physical_${scene}_check PROPERTIES LABELS "regression" FIXTURES_REQUIRED lg_${scene}
    PASS_REGULAR_EXPRESSION "PASS")
endforeach()
# a deliberately poor solve (one Newton iteration per stage, which the TS-tied test cannot pass at
# the first step) is rejected and retried smaller, never accepted: rejections, and no energy rise
add_test(NAME lg_poor_solve_rejected COMMAND $<TARGET_FILE:spamguv> -scene smooth-static-lg -geom_radius 5 -ts_max_time 2
  -ts_max_steps 40 -snes_max_it 1 -mon_progress 0 -mon_file ${CMAKE_CURRENT_BINARY_DIR}/lg_poor.csv -options_left)
set_tests_properties(lg_poor_solve_rejected PROPERTIES FIXTURES_SETUP lg_poor LABELS "regression"
  ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}")
add_test(NAME lg_poor_solve_rejected_check COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/regression/check_lg_run.py
  ${CMAKE_CURRENT_BINARY_DIR}/lg_poor.csv --after 0 --min-rejections 10)
set_tests_properties(lg_poor_solve_rejected_check PROPERTIES LABELS "regression" FIXTURES_REQUIRED lg_poor
  PASS_REGULAR_EXPRESSION "PASS")
# every type in PETSc's TSList on smooth-static-ch to 10 us: the right answer (error within
# steps x tol of bdf:1e-8) or a refusal before the first step; the study exits non-zero otherwise
add_test(NAME study_tstypes COMMAND $<TARGET_FILE:spamguv> -study tstypes -scene smooth-static-ch -ts_max_time 10 -tt_tol 1e-4
  -tt_file ${CMAKE_CURRENT_BINARY_DIR}/tstypes.csv)
set_tests_properties(study_tstypes PROPERTIES LABELS "regression" ENVIRONMENT "${SPAMGUV_TEST_ENV}")
set_tests_properties(study_workprecision study_temporal study_stiffness study_spatial study_bench PROPERTIES LABELS "regression"
  ENVIRONMENT "${SPAMGUV_TEST_ENV}" FAIL_REGULAR_EXPRESSION "${SPAMGUV_OPTIONS_LEFT_FAIL}")

# the sanitizer build (-DSPAMGUV_SANITIZE=ON): every test runs with these options, and any report
# fails it. Open MPI and PETSc are built without frame pointers, so the fast unwinder stops at
# their first frame; the slow one (fast_unwind_on_malloc=0) gives the whole allocation stacks that
# the suppressions (Open MPI's own start-up and shut-down only) need to match.
if(SPAMGUV_SANITIZE)
  set(SPAMGUV_SANITIZER_DIR ${CMAKE_CURRENT_SOURCE_DIR}/sanitizer)
  get_property(SPAMGUV_ALL_TESTS DIRECTORY PROPERTY TESTS)
  set_property(TEST ${SPAMGUV_ALL_TESTS} APPEND PROPERTY ENVIRONMENT
    "ASAN_OPTIONS=detect_leaks=1:fast_unwind_on_malloc=0:check_initialization_order=1"
    "LSAN_OPTIONS=suppressions=${SPAMGUV_SANITIZER_DIR}/lsan.supp:print_suppressions=0"
    "UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1")
  set_property(TEST ${SPAMGUV_ALL_TESTS} APPEND PROPERTY FAIL_REGULAR_EXPRESSION
    "ERROR: AddressSanitizer" "ERROR: LeakSanitizer" "runtime error: ")
endif()

# Every test has a time limit, so that a process that hangs fails its own test (the output driver
# first prints the hung run's backtrace) instead of stalling the whole suite. The sanitizer
# build runs some ten times slower; the expensive label holds the long whole-scene runs.
if(SPAMGUV_SANITIZE)
  set(SPAMGUV_TEST_TIMEOUT 1800 CACHE STRING "Time limit of each test [s]")
else()
  set(SPAMGUV_TEST_TIMEOUT 600 CACHE STRING "Time limit of each test [s]")
endif()
get_property(SPAMGUV_EVERY_TEST DIRECTORY PROPERTY TESTS)
set_tests_properties(${SPAMGUV_EVERY_TEST} PROPERTIES TIMEOUT ${SPAMGUV_TEST_TIMEOUT})
# Open MPI: a process started without mpiexec (a singleton) runs isolated, without forking the
# orted daemon it would otherwise start, and which then holds the process's output pipes open
# until it exits itself; no test spawns processes through MPI.
set_property(TEST ${SPAMGUV_EVERY_TEST} APPEND PROPERTY ENVIRONMENT "OMPI_MCA_ess_singleton_isolated=1")
# No test reads or writes the user's vesicle cache (-geom_cache): every run anneals, so that the
# runs on 1 and 2 ranks each anneal their own; the cache tests give directories of their own.
set_property(TEST ${SPAMGUV_EVERY_TEST} APPEND PROPERTY ENVIRONMENT "SPAMGUV_CACHE=none")
set_tests_properties(scene_smooth-dent-ch_full PROPERTIES TIMEOUT 7200)
