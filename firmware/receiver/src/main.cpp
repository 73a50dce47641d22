// bodypad receiver: nRF24L01+ radios -> USB serial.
//
// Each radio serves one sensor group on its own channel (the paper, §III-A: one receiver per
// group of senders) and listens on six pipes. A radio payload is one encoded frame followed by
// 0x00 (PROTOCOL.md section 5) and goes to the serial port unchanged and whole, so frames from
// different radios never interleave. The receiver does not decode frames: checking them is the
// host's job (bodypad's Framer counts and resynchronises). After boot it writes one 0x00 so the
// host's reader starts at a frame boundary (section 2).
//
// LED: N flashes at boot = radio N (1-based) not found (the others still run); then it toggles
// with every forwarded payload, so it flickers with traffic and stays still when nothing arrives.
#include <Arduino.h>
#include <RF24.h>
#include <SPI.h>

#include "bodypad_node.h"
#include "bodypad_protocol.h"
#include "config.h"

namespace {

struct RadioPins {
    uint8_t ce;
    uint8_t csn;
    uint8_t group;
};

const RadioPins RADIO_PINS[] = RECEIVER_RADIOS;
const uint8_t RADIO_COUNT = sizeof RADIO_PINS / sizeof RADIO_PINS[0];

// Pins are given to begin() (RF24 1.4+), so the number of radios is whatever RECEIVER_RADIOS lists.
RF24 radios[RADIO_COUNT];
bool radio_ok[RADIO_COUNT];
bool led = false;

bool start_radio(RF24 &radio, const RadioPins &pins)
{
    const uint8_t group = pins.group;
    static const uint8_t channels[] = RADIO_GROUP_CHANNELS;
    if (!radio.begin(pins.ce, pins.csn) || !radio.isChipConnected()) {
        return false;
    }
    // Same air settings as the sensor nodes (sensor_node/src/main.cpp, radio_begin).
    radio.setChannel(channels[group % sizeof channels]);
    radio.setDataRate(RF24_2MBPS);
    radio.setPALevel(RADIO_PA_LEVEL);
    radio.setCRCLength(RF24_CRC_16);
    radio.setAddressWidth(BP_RADIO_ADDRESS_WIDTH);
    radio.setAutoAck(true);
    radio.enableDynamicPayloads();
    for (uint8_t pipe = 0; pipe < BP_RADIO_PIPES; ++pipe) {
        uint8_t address[BP_RADIO_ADDRESS_WIDTH];
        bp_radio_address(group, pipe, address);
        radio.openReadingPipe(pipe, address);
    }
    radio.startListening();
    return true;
}

void flash(uint8_t times)
{
    for (uint8_t i = 0; i < times; ++i) {
        digitalWrite(PIN_LED, HIGH);
        delay(150);
        digitalWrite(PIN_LED, LOW);
        delay(250);
    }
    delay(800);
}

} // namespace

void setup()
{
    pinMode(PIN_LED, OUTPUT);
#if defined(ARDUINO_ARCH_ESP32)
    Serial.setTxBufferSize(2048); // a burst from every radio at once never blocks the loop
#endif
    Serial.begin(RECEIVER_SERIAL_BAUD);
    for (uint8_t i = 0; i < RADIO_COUNT; ++i) {
        radio_ok[i] = start_radio(radios[i], RADIO_PINS[i]);
        if (!radio_ok[i]) {
            flash((uint8_t)(i + 1));
        }
    }
    const uint8_t delimiter = 0;
    Serial.write(&delimiter, 1);
}

void loop()
{
    uint8_t payload[BP_RADIO_PAYLOAD_MAX];
    uint8_t out[BP_RADIO_PAYLOAD_MAX + 1];
    for (uint8_t i = 0; i < RADIO_COUNT; ++i) {
        RF24 &radio = radios[i];
        uint8_t pipe;
        if (!radio_ok[i]) {
            continue;
        }
        // Drain this radio's 3-deep RX FIFO, then move to the next radio.
        while (radio.available(&pipe)) {
            uint8_t len = radio.getDynamicPayloadSize(); // 0 (and FIFO flushed) when corrupt
            if (len == 0) {
                continue;
            }
            radio.read(payload, len);
            size_t n = bp_relay_payload(payload, len, out, sizeof out);
            if (n != 0) {
                Serial.write(out, n);
                led = !led;
                digitalWrite(PIN_LED, led ? HIGH : LOW);
            }
        }
    }
}
