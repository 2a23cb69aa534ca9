# Cluster tests (label "cluster"): demlabd's Slurm executor against a real single-node Slurm
# that the driver starts on this machine (munged, slurmctld, slurmd from Debian's packages).
# Skipped (exit 77) only where Slurm or munge is not installed or cannot start.
if(NOT TARGET demlabd OR NOT TARGET demlab)
  return()
endif()
add_test(NAME cluster_slurm
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/slurm_cluster_test.py
                 --demlabd $<TARGET_FILE:demlabd> --demlab $<TARGET_FILE:demlab>)
set_tests_properties(cluster_slurm PROPERTIES LABELS cluster SKIP_RETURN_CODE 77 TIMEOUT 200)
