# The Python client (client/python) installs with pip without an index.
add_test(NAME python_client_install
         COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/pip_install_check.py
                 ${PROJECT_SOURCE_DIR}/client/python)
set_tests_properties(python_client_install PROPERTIES SKIP_RETURN_CODE 77 LABELS python
                     TIMEOUT 120)
