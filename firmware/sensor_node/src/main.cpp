// bodypad sensor node: one IMU over I2C, frames over an nRF24L01+ to the group's receiver.
//
// What goes on air (PROTOCOL.md sections 3-5): HELLO at power-up and every 2 s, one SAMPLE (or
// SAMPLE_MAG) per IMU sample, STATUS about once a second. Every radio payload is one wire frame,
// COBS(raw) + 0x00, built by firmware/common (bodypad_node.c / bodypad_protocol.c).
//
// Timing: the IMU samples at its own fixed output data rate; its data-ready interrupt stamps the
// sample with micros() (t_device_us, wraps every 2^32 us like the field). A sample the loop had no
// time to read is counted as dropped and skipped in seq so the host sees the gap (section 7).
#include <Arduino.h>
#include <RF24.h>
#include <SPI.h>
#include <Wire.h>

#include "bodypad_node.h"
#include "bodypad_protocol.h"
#include "config.h"
#include "imu.h"
#include "imu_icm20948.h"
#include "imu_mpu6050.h"

#if defined(ARDUINO_ARCH_ESP32)
#define BP_ISR IRAM_ATTR
#else
#define BP_ISR
#endif

namespace {

class WireBus : public I2cBus {
public:
    bool writeRegister(uint8_t address, uint8_t reg, uint8_t value) override
    {
        Wire.beginTransmission(address);
        Wire.write(reg);
        Wire.write(value);
        return Wire.endTransmission() == 0;
    }

    bool readRegisters(uint8_t address, uint8_t reg, uint8_t *out, uint8_t count) override
    {
        Wire.beginTransmission(address);
        Wire.write(reg);
        if (Wire.endTransmission(false) != 0) { // repeated start
            return false;
        }
        if (Wire.requestFrom(address, count) != count) {
            return false;
        }
        for (uint8_t i = 0; i < count; ++i) {
            out[i] = (uint8_t)Wire.read();
        }
        return true;
    }

    void delayMs(uint16_t ms) override { delay(ms); }
};

WireBus bus;
#if IMU_PART == IMU_PART_ICM20948
Icm20948 imu(bus, IMU_I2C_ADDRESS);
#else
Mpu6050 imu(bus, IMU_I2C_ADDRESS);
#endif
RF24 radio(PIN_RADIO_CE, PIN_RADIO_CSN);
bp_node_t node;
bp_node_health_t health = {BP_BATTERY_MV_UNKNOWN, BP_BATTERY_PCT_UNKNOWN, BP_RSSI_UNKNOWN,
                           BP_TEMPERATURE_UNKNOWN};

// Written by the data-ready interrupt, read with interrupts off.
volatile uint32_t isr_t_us = 0;
volatile uint8_t isr_pending = 0;
volatile uint16_t isr_missed = 0;

// LED: on during setup; N flashes repeating = error N (2: IMU, 3: radio); running: a short flash
// with every HELLO (every 2 s); on solid while samples are not being acknowledged.
uint32_t led_flash_until_ms = 0;
uint32_t last_failure_ms = 0;
bool any_failure = false;
uint32_t last_battery_ms = 0;

void BP_ISR on_data_ready()
{
    uint32_t t = micros();
    if (isr_pending && isr_missed < 0xFFFFu) {
        ++isr_missed; // the previous sample was overwritten before the loop read it
    }
    isr_t_us = t;
    isr_pending = 1;
}

void blink_error(uint8_t flashes)
{
    for (uint8_t i = 0; i < flashes; ++i) {
        digitalWrite(PIN_LED, HIGH);
        delay(150);
        digitalWrite(PIN_LED, LOW);
        delay(250);
    }
    delay(1200);
}

uint32_t board_uid()
{
#if SENSOR_UID != 0
    return SENSOR_UID;
#elif defined(ARDUINO_ARCH_ESP32)
    uint64_t mac = ESP.getEfuseMac(); // 48-bit factory MAC
    return (uint32_t)(mac ^ (mac >> 32));
#else
    return 0; // the ATmega328P has no unique id
#endif
}

void measure_battery()
{
#if defined(ARDUINO_ARCH_ESP32)
    uint32_t pin_mv = analogReadMilliVolts(PIN_BATTERY); // eFuse-calibrated
    health.battery_mv = bp_battery_mv_from_pin_mv(pin_mv, BATTERY_R_TOP_OHM, BATTERY_R_BOTTOM_OHM);
#else
    uint16_t raw = (uint16_t)analogRead(PIN_BATTERY);
    health.battery_mv = bp_battery_mv_from_adc(raw, BATTERY_ADC_COUNTS, BATTERY_ADC_VREF_MV, BATTERY_R_TOP_OHM,
                                               BATTERY_R_BOTTOM_OHM);
#endif
    health.battery_pct = bp_battery_pct_lipo(health.battery_mv);
}

bool send(const uint8_t *frame, size_t len)
{
    // Blocks until the receiver's ACK or the last retry (RADIO_RETRY_COUNT); len <= 31 < 32.
    return radio.write(frame, (uint8_t)len);
}

bool radio_begin()
{
    static const uint8_t channels[] = RADIO_GROUP_CHANNELS;
    uint8_t address[BP_RADIO_ADDRESS_WIDTH];
    if (!radio.begin() || !radio.isChipConnected()) {
        return false;
    }
    radio.setChannel(channels[SENSOR_GROUP % sizeof channels]);
    radio.setDataRate(RF24_2MBPS);
    radio.setPALevel(RADIO_PA_LEVEL);
    radio.setCRCLength(RF24_CRC_16);
    radio.setAddressWidth(BP_RADIO_ADDRESS_WIDTH);
    radio.setAutoAck(true);
    radio.enableDynamicPayloads(); // payload = exactly one wire frame (PROTOCOL.md section 5)
    radio.setRetries(RADIO_RETRY_DELAY, RADIO_RETRY_COUNT);
    bp_radio_address(SENSOR_GROUP, SENSOR_PIPE, address);
    radio.openWritingPipe(address);
    radio.stopListening();
    return true;
}

bool imu_begin()
{
    ImuConfig config = {IMU_ODR_HZ, IMU_ACC_RANGE_G, IMU_GYR_RANGE_DPS};
    return imu.begin(config);
}

} // namespace

void setup()
{
    pinMode(PIN_LED, OUTPUT);
    digitalWrite(PIN_LED, HIGH);
#if defined(ARDUINO_ARCH_ESP32)
    Wire.begin(PIN_I2C_SDA, PIN_I2C_SCL);
    analogSetPinAttenuation(PIN_BATTERY, ADC_11db);
#else
    Wire.begin();
    analogReference(INTERNAL); // 1.1 V
    // The first conversion after switching the reference may be wrong (ATmega328P datasheet, ADC
    // "Changing Channel or Reference Selection"): discard it.
    analogRead(PIN_BATTERY);
#endif
    Wire.setClock(I2C_CLOCK_HZ);

    while (!imu_begin()) {
        blink_error(2);
    }
    while (!radio_begin()) {
        blink_error(3);
    }

    bp_hello_t hello;
    memset(&hello, 0, sizeof hello);
    hello.sensor_id = SENSOR_ID;
    hello.imu_model = imu.model();
    hello.acc_range_g = imu.accRangeG();
    hello.flags = imu.hasMag() ? BP_HELLO_FLAG_HAS_MAG : 0;
    hello.gyr_range_dps = imu.gyrRangeDps();
    hello.mag_range_uT = imu.magRangeUt();
    hello.odr_hz = imu.odrHz();
    hello.fw_major = FW_MAJOR;
    hello.fw_minor = FW_MINOR;
    hello.fw_patch = FW_PATCH;
    hello.uid = board_uid();
    bp_node_init(&node, &hello, millis());
    measure_battery();

    // PROTOCOL.md section 2: a sender writes a 0x00 before its first frame after power-up.
    const uint8_t idle = 0;
    send(&idle, 1);

#if PIN_IMU_INT >= 0
    pinMode(PIN_IMU_INT, INPUT);
    attachInterrupt(digitalPinToInterrupt(PIN_IMU_INT), on_data_ready, RISING);
#endif
    digitalWrite(PIN_LED, LOW);
}

void loop()
{
    uint8_t frame[BP_MAX_WIRE_FRAME];
    uint32_t now_ms = millis();
    bool ready;
    uint32_t t_us;
    uint16_t missed;

#if PIN_IMU_INT >= 0
    noInterrupts();
    ready = isr_pending;
    t_us = isr_t_us;
    missed = isr_missed;
    isr_pending = 0;
    isr_missed = 0;
    interrupts();
#else
    ready = imu.dataReady();
    t_us = micros();
    missed = 0;
#endif

    if (ready) {
        ImuSample s;
        if (missed) {
            bp_node_missed(&node, missed);
        }
        if (imu.read(s)) {
            size_t n = bp_node_sample_frame(&node, t_us, s.acc, s.gyr, imu.hasMag() ? s.mag : NULL, frame,
                                            sizeof frame);
            if (n != 0 && !send(frame, n)) {
                bp_node_send_failed(&node);
                any_failure = true;
                last_failure_ms = now_ms;
            }
            health.temperature_cdeg = s.temperature_cdeg;
        } else {
            bp_node_missed(&node, 1); // taken by the IMU, lost on the bus
        }
    }

    if ((uint32_t)(now_ms - last_battery_ms) >= BP_NODE_STATUS_PERIOD_MS) {
        last_battery_ms = now_ms;
        measure_battery();
    }
    size_t n = bp_node_periodic_frame(&node, now_ms, &health, frame, sizeof frame);
    if (n != 0) {
        // wire = COBS code, version, type, ...: version and type are never 0, so no code byte
        // falls between them (PROTOCOL.md sections 1 and 2).
        if (frame[2] == BP_TYPE_HELLO) {
            led_flash_until_ms = now_ms + 30;
        }
        send(frame, n);
    }

    bool failing = any_failure && (uint32_t)(now_ms - last_failure_ms) < 1000u;
    bool flashing = (int32_t)(led_flash_until_ms - now_ms) > 0;
    digitalWrite(PIN_LED, (failing || flashing) ? HIGH : LOW);
}
