# examples/consumer is a project of its own (it needs an installed imulab);
# its test installs this build tree into a scratch prefix and builds it.
add_test(NAME examples.consumer_install
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/consumer/test_consumer.sh ${PROJECT_BINARY_DIR}
          ${CMAKE_CURRENT_SOURCE_DIR}/consumer ${CMAKE_CURRENT_BINARY_DIR}/consumer_test)
set_tests_properties(examples.consumer_install PROPERTIES LABELS e2e TIMEOUT 240)
if(IMULAB_SANITIZE_LABEL)
  # The installed libraries are instrumented, so the consumer links the same
  # sanitizers (test_consumer.sh passes CXXFLAGS and LDFLAGS on).
  set_property(TEST examples.consumer_install APPEND PROPERTY ENVIRONMENT
    "CXXFLAGS=-fsanitize=${IMULAB_SANITIZE_LIST}" "LDFLAGS=-fsanitize=${IMULAB_SANITIZE_LIST}")
  set_property(TEST examples.consumer_install APPEND PROPERTY LABELS ${IMULAB_SANITIZE_LABEL})
endif()
