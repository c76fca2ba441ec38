# Reference firmware for an Arduino Mega 2560 (see ../README.md).
# Needs Debian's arduino-mk gcc-avr avr-libc arduino-core-avr (../check.sh installs them).
#   make                  -> build-mega-atmega2560/sonarmap_robot.hex
#   make upload           -> flash it (set MONITOR_PORT, e.g. MONITOR_PORT=/dev/ttyACM0)
BOARD_TAG = mega
BOARD_SUB = atmega2560
ARDUINO_DIR = /usr/share/arduino
# The Debian core 1.8.7's WString.cpp needs DECIMAL_DIG with gcc-avr 5.4.
CPPFLAGS += -DDECIMAL_DIG=9
# A 256-byte receive buffer: commands arriving while a sonar ping blocks (<= 15 ms) are kept.
CPPFLAGS += -DSERIAL_RX_BUFFER_SIZE=256
include /usr/share/arduino/Arduino.mk
