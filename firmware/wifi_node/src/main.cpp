// bodypad Wi-Fi node (ESP32): the same frames as the radio sensor node, as UDP datagrams.
//
// Each datagram holds whole wire frames, COBS(raw) + 0x00 (PROTOCOL.md section 2): one SAMPLE /
// SAMPLE_MAG, followed by a HELLO or STATUS when one is due (sections 3 and 7). The first datagram
// after boot starts with a 0x00. The host's udp:// source splits datagrams at the delimiter.
//
// LED: blinking while joining the network; N flashes repeating = error N (2: IMU, 4: no network
// configured at build time); running: a short flash with every HELLO, on solid while datagrams
// cannot be sent.
#include <Arduino.h>
#include <WiFi.h>
#include <WiFiUdp.h>
#include <Wire.h>

#include "bodypad_node.h"
#include "bodypad_protocol.h"
#include "config.h"
#include "imu.h"
#include "imu_icm20948.h"
#include "imu_mpu6050.h"

#if !defined(ARDUINO_ARCH_ESP32)
#error "the Wi-Fi node is for the ESP32 (PlatformIO env esp32)"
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
        if (Wire.endTransmission(false) != 0) {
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
WiFiUDP udp;
IPAddress host;
bp_node_t node;
bp_node_health_t health = {BP_BATTERY_MV_UNKNOWN, BP_BATTERY_PCT_UNKNOWN, BP_RSSI_UNKNOWN,
                           BP_TEMPERATURE_UNKNOWN};

volatile uint32_t isr_t_us = 0;
volatile uint8_t isr_pending = 0;
volatile uint16_t isr_missed = 0;
bool first_datagram = true;
uint32_t led_flash_until_ms = 0;
uint32_t last_failure_ms = 0;
bool any_failure = false;
uint32_t last_battery_ms = 0;
uint32_t last_reconnect_ms = 0;

void IRAM_ATTR on_data_ready()
{
    uint32_t t = micros();
    if (isr_pending && isr_missed < 0xFFFFu) {
        ++isr_missed;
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

void measure_battery()
{
    uint32_t pin_mv = analogReadMilliVolts(PIN_BATTERY);
    health.battery_mv = bp_battery_mv_from_pin_mv(pin_mv, BATTERY_R_TOP_OHM, BATTERY_R_BOTTOM_OHM);
    health.battery_pct = bp_battery_pct_lipo(health.battery_mv);
    if (WiFi.status() == WL_CONNECTED) {
        long rssi = WiFi.RSSI();
        health.rssi_dbm = (int8_t)(rssi < -128 ? -128 : (rssi > 126 ? 126 : rssi));
    } else {
        health.rssi_dbm = BP_RSSI_UNKNOWN;
    }
}

bool send_datagram(const uint8_t *data, size_t len)
{
    if (WiFi.status() != WL_CONNECTED) {
        return false;
    }
    if (!udp.beginPacket(host, BODYPAD_UDP_PORT)) {
        return false;
    }
    if (first_datagram) {
        udp.write((uint8_t)0); // PROTOCOL.md section 2: a 0x00 before the first frame
    }
    udp.write(data, len);
    bool ok = udp.endPacket() == 1;
    if (ok) {
        first_datagram = false;
    }
    return ok;
}

void join_network()
{
    bool led = false;
    WiFi.mode(WIFI_STA);
    WiFi.setSleep(false); // modem sleep adds tens of ms of latency
    WiFi.begin(WIFI_SSID, WIFI_PASSWORD);
    while (WiFi.status() != WL_CONNECTED) {
        led = !led;
        digitalWrite(PIN_LED, led ? HIGH : LOW);
        delay(250);
    }
}

} // namespace

void setup()
{
    pinMode(PIN_LED, OUTPUT);
    digitalWrite(PIN_LED, HIGH);
    Wire.begin(PIN_I2C_SDA, PIN_I2C_SCL);
    Wire.setClock(I2C_CLOCK_HZ);
    analogSetPinAttenuation(PIN_BATTERY, ADC_11db);
    // Built without BODYPAD_WIFI_SSID / BODYPAD_HOST in the environment: nothing to send to.
    while (WIFI_SSID[0] == '\0' || !host.fromString(BODYPAD_HOST)) {
        blink_error(4);
    }

    ImuConfig config = {IMU_ODR_HZ, IMU_ACC_RANGE_G, IMU_GYR_RANGE_DPS};
    while (!imu.begin(config)) {
        blink_error(2);
    }
    join_network();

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
#if SENSOR_UID != 0
    hello.uid = SENSOR_UID;
#else
    uint64_t mac = ESP.getEfuseMac();
    hello.uid = (uint32_t)(mac ^ (mac >> 32));
#endif
    bp_node_init(&node, &hello, millis());
    measure_battery();

#if PIN_IMU_INT >= 0
    pinMode(PIN_IMU_INT, INPUT);
    attachInterrupt(digitalPinToInterrupt(PIN_IMU_INT), on_data_ready, RISING);
#endif
    digitalWrite(PIN_LED, LOW);
}

void loop()
{
    uint8_t datagram[2 * BP_MAX_WIRE_FRAME];
    size_t len = 0;
    size_t sample_len = 0;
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
            sample_len = bp_node_sample_frame(&node, t_us, s.acc, s.gyr, imu.hasMag() ? s.mag : NULL, datagram,
                                              sizeof datagram);
            len = sample_len;
            health.temperature_cdeg = s.temperature_cdeg;
        } else {
            bp_node_missed(&node, 1);
        }
    }
    if ((uint32_t)(now_ms - last_battery_ms) >= BP_NODE_STATUS_PERIOD_MS) {
        last_battery_ms = now_ms;
        measure_battery();
    }
    size_t n = bp_node_periodic_frame(&node, now_ms, &health, datagram + len, sizeof datagram - len);
    if (n != 0 && datagram[len + 2] == BP_TYPE_HELLO) { // wire = code, version, type, ...
        led_flash_until_ms = now_ms + 30;
    }
    len += n;

    if (len != 0 && !send_datagram(datagram, len)) {
        if (sample_len != 0) {
            bp_node_send_failed(&node);
        }
        any_failure = true;
        last_failure_ms = now_ms;
        if (WiFi.status() != WL_CONNECTED && (uint32_t)(now_ms - last_reconnect_ms) >= 5000u) {
            last_reconnect_ms = now_ms;
            WiFi.reconnect();
        }
    }
    bool failing = any_failure && (uint32_t)(now_ms - last_failure_ms) < 1000u;
    bool flashing = (int32_t)(led_flash_until_ms - now_ms) > 0;
    digitalWrite(PIN_LED, (failing || flashing) ? HIGH : LOW);
}
