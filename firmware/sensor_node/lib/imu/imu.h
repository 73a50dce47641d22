// One small interface for every IMU part the sensor node can drive, and the I2C register access
// the drivers need. Plain C++11 without Arduino headers, so the drivers also build on the host
// against simulated register maps (firmware/test/test_drivers.cpp).
#ifndef BODYPAD_IMU_H
#define BODYPAD_IMU_H

#include <stdint.h>

// Register reads and writes on one I2C bus. On the board this is Wire (main.cpp); in the host
// tests, simulated devices.
class I2cBus {
public:
    // Write one register; false when the device did not acknowledge.
    virtual bool writeRegister(uint8_t address, uint8_t reg, uint8_t value) = 0;
    // Burst read of `count` consecutive registers from `reg` (repeated start); false on a bus error.
    virtual bool readRegisters(uint8_t address, uint8_t reg, uint8_t *out, uint8_t count) = 0;
    virtual void delayMs(uint16_t ms) = 0;

protected:
    ~I2cBus() {}
};

// What the node asks for; a driver picks the nearest setting its part has and reports it.
struct ImuConfig {
    uint16_t odr_hz;        // output data rate
    uint8_t acc_range_g;    // +-g
    uint16_t gyr_range_dps; // +-deg/s
};

// One sample in wire counts (PROTOCOL.md section 6: +-32768 = +- the announced full scale), in the
// accelerometer/gyroscope axes of the part.
struct ImuSample {
    int16_t acc[3];
    int16_t gyr[3];
    int16_t mag[3];           // only for parts with a magnetometer, already in the IMU axes
    int16_t temperature_cdeg; // die temperature, 0.01 degC
};

class ImuDriver {
public:
    // Reset the part, check its identity, configure ranges, rate, filters and the data-ready
    // interrupt. False when the part does not answer or is not the expected one.
    virtual bool begin(const ImuConfig &config) = 0;
    // Polled data-ready flag, for boards without the interrupt line wired.
    virtual bool dataReady() = 0;
    // Read the newest sample; false on a bus error.
    virtual bool read(ImuSample &out) = 0;

    // What begin() actually configured, for HELLO (PROTOCOL.md section 4).
    virtual uint8_t model() const = 0; // BP_IMU_* id
    virtual bool hasMag() const = 0;
    virtual uint16_t magRangeUt() const = 0;
    uint16_t odrHz() const { return odr_hz_; }
    uint8_t accRangeG() const { return acc_range_g_; }
    uint16_t gyrRangeDps() const { return gyr_range_dps_; }

protected:
    ~ImuDriver() {}
    uint16_t odr_hz_ = 0;
    uint8_t acc_range_g_ = 0;
    uint16_t gyr_range_dps_ = 0;
};

namespace imu_util {

// Big-endian 16-bit register pair (InvenSense parts: high byte first).
inline int16_t be16(const uint8_t *p)
{
    int32_t v = (int32_t)(((uint32_t)p[0] << 8) | p[1]);
    return (int16_t)(v >= 32768 ? v - 65536 : v);
}

// Little-endian 16-bit register pair (AKM magnetometers: low byte first).
inline int16_t le16(const uint8_t *p)
{
    int32_t v = (int32_t)(((uint32_t)p[1] << 8) | p[0]);
    return (int16_t)(v >= 32768 ? v - 65536 : v);
}

// -v without overflowing at -32768.
inline int16_t neg16(int16_t v)
{
    return v == -32768 ? (int16_t)32767 : (int16_t)-v;
}

// Index of the smallest entry of `table` (ascending) that is >= want, else the last one.
inline uint8_t pick_at_least(const uint16_t *table, uint8_t n, uint16_t want)
{
    for (uint8_t i = 0; i < n; ++i) {
        if (table[i] >= want) {
            return i;
        }
    }
    return (uint8_t)(n - 1);
}

// num / den rounded half away from zero, den > 0.
inline int32_t div_round(int32_t num, int32_t den)
{
    return num >= 0 ? (num + den / 2) / den : -((-num + den / 2) / den);
}

} // namespace imu_util

#endif
