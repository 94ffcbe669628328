# graspd study (server/study*.cpp, engine/study): end to end with real child processes, a real
# single-node Slurm (skipped unless root with slurm-wlm and munge installed), the Kubernetes
# manifests against the Kubernetes schemas, and the report in headless chromium.
#   npm ci --prefix tests/study   (kubernetes-models, yaml; scripts/test.sh does it)
set(GRASPD_STUDY_TESTS ${CMAKE_CURRENT_SOURCE_DIR}/study)
add_test(NAME study_run COMMAND bash ${GRASPD_STUDY_TESTS}/study_run_test.sh)
set_tests_properties(study_run PROPERTIES ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>" TIMEOUT 600)
add_test(NAME study_slurm COMMAND bash ${GRASPD_STUDY_TESTS}/slurm_test.sh)
set_tests_properties(study_slurm PROPERTIES ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>" TIMEOUT 900
                     SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
find_program(GRASPD_STUDY_NODE node)
if(GRASPD_STUDY_NODE)
  add_test(NAME study_k8s_manifest COMMAND ${GRASPD_STUDY_NODE} --test ${GRASPD_STUDY_TESTS}/k8s_manifest.test.mjs)
  add_test(NAME study_report_browser COMMAND ${GRASPD_STUDY_NODE} --test ${GRASPD_STUDY_TESTS}/report.test.mjs)
  set_tests_properties(study_report_browser PROPERTIES ENVIRONMENT "GRASPD_BIN=$<TARGET_FILE:graspd>" TIMEOUT 600)
endif()
