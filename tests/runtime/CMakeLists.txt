# The device a command computes on (--device).
dmcf_add_test(test_device LABEL cli SOURCES test_device.cpp LIBS dmcf_runtime dmcf_ops)
