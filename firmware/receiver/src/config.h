// Receiver configuration: which radios are fitted and which sensor group each one serves. Values
// can be overridden from platformio.ini build_flags.
#ifndef BODYPAD_RECEIVER_CONFIG_H
#define BODYPAD_RECEIVER_CONFIG_H

#ifndef RECEIVER_SERIAL_BAUD
#define RECEIVER_SERIAL_BAUD 921600
#endif

// Channel per group; must match the sensor nodes' RADIO_GROUP_CHANNELS (sensor_node/src/config.h).
#ifndef RADIO_GROUP_CHANNELS
#define RADIO_GROUP_CHANNELS {76, 80, 72, 68}
#endif
#ifndef RADIO_PA_LEVEL
#define RADIO_PA_LEVEL RF24_PA_HIGH // the receiver sends only ACKs
#endif

// One entry per radio: CE pin, CSN pin, sensor group. The radios share SCK, MOSI and MISO. Each
// listens on pipes 0-5 of its group (bp_radio_address in firmware/common/bodypad_node.h), so up
// to six sensors per radio; the sensor nodes put five in a group.
#if defined(ARDUINO_ARCH_ESP32)
#ifndef RECEIVER_RADIOS
#define RECEIVER_RADIOS {{17, 5, 0}, {16, 15, 1}, {27, 26, 2}} // VSPI: SCK 18, MISO 19, MOSI 23
#endif
#define PIN_LED 2
#else
#ifndef RECEIVER_RADIOS
#define RECEIVER_RADIOS {{9, 10, 0}, {7, 8, 1}} // SPI: SCK 13, MISO 12, MOSI 11
#endif
#define PIN_LED 4 // external LED + 330 ohm: the on-board LED is on D13 = SCK
#endif

#endif
