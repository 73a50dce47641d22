// InvenSense MPU-6050 driver; register citations in imu_mpu6050.h.
#include "imu_mpu6050.h"

using imu_util::be16;

namespace {

// RM Register 27 FS_SEL 0..3 and Register 28 AFS_SEL 0..3.
const uint16_t GYRO_RANGES_DPS[] = {250, 500, 1000, 2000};
const uint16_t ACCEL_RANGES_G[] = {2, 4, 8, 16};

// RM Register 26, DLPF_CFG 1..6: gyroscope bandwidth in Hz (the accelerometer's is about the same:
// 184, 94, 44, 21, 10, 5 Hz). With DLPF_CFG 1..6 the gyroscope output rate is 1 kHz (Register 25).
const uint16_t DLPF_GYRO_BW_HZ[] = {188, 98, 42, 20, 10, 5};
const uint16_t GYRO_OUTPUT_RATE_HZ = 1000;

} // namespace

bool Mpu6050::begin(const ImuConfig &config)
{
    using namespace mpu6050;
    uint8_t who = 0;

    // Reset (RM Register 107), then the signal paths as well (Register 104; the register map asks
    // for both over SPI, and it is harmless over I2C).
    if (!write(PWR_MGMT_1, PWR_DEVICE_RESET)) {
        return false;
    }
    bus_.delayMs(100);
    write(SIGNAL_PATH_RESET, RESET_GYRO_ACCEL_TEMP);
    bus_.delayMs(100);
    if (!bus_.readRegisters(address_, WHO_AM_I, &who, 1) || who != WHO_AM_I_VALUE) {
        return false;
    }
    // Wake up with the X gyroscope PLL as clock: RM Register 107 recommends a gyroscope reference
    // over the internal 8 MHz oscillator for stability.
    if (!write(PWR_MGMT_1, PWR_CLKSEL_PLL_XGYRO)) {
        return false;
    }
    bus_.delayMs(10);

    // Low-pass filter: the widest bandwidth at or below half the output data rate (Nyquist).
    uint16_t want_odr = config.odr_hz ? config.odr_hz : 200;
    dlpf_cfg_ = 6;
    for (uint8_t i = 0; i < 6; ++i) {
        if ((uint32_t)DLPF_GYRO_BW_HZ[i] * 2u <= want_odr) {
            dlpf_cfg_ = (uint8_t)(i + 1);
            break;
        }
    }
    // Sample rate = 1 kHz / (1 + SMPLRT_DIV), nearest to the request.
    uint32_t div = (GYRO_OUTPUT_RATE_HZ + want_odr / 2u) / want_odr;
    div = div < 1u ? 1u : (div > 256u ? 256u : div);
    smplrt_div_ = (uint8_t)(div - 1u);
    odr_hz_ = (uint16_t)((GYRO_OUTPUT_RATE_HZ + div / 2u) / div);

    uint8_t fs = imu_util::pick_at_least(GYRO_RANGES_DPS, 4, config.gyr_range_dps);
    uint8_t afs = imu_util::pick_at_least(ACCEL_RANGES_G, 4, config.acc_range_g);
    gyr_range_dps_ = GYRO_RANGES_DPS[fs];
    acc_range_g_ = (uint8_t)ACCEL_RANGES_G[afs];

    bool ok = write(CONFIG, dlpf_cfg_) && write(SMPLRT_DIV, smplrt_div_) &&
              write(GYRO_CONFIG, (uint8_t)(fs << 3)) && write(ACCEL_CONFIG, (uint8_t)(afs << 3)) &&
              write(USER_CTRL, 0x00) && // FIFO and I2C master off
              write(INT_PIN_CFG, INT_PIN_CFG_VALUE) && write(INT_ENABLE, INT_DATA_RDY);
    return ok;
}

bool Mpu6050::dataReady()
{
    uint8_t status = 0;
    return bus_.readRegisters(address_, mpu6050::INT_STATUS, &status, 1) && (status & mpu6050::INT_DATA_RDY);
}

bool Mpu6050::read(ImuSample &out)
{
    // One burst over RM Registers 59-72: accel x, y, z, temperature, gyro x, y, z, big-endian.
    uint8_t b[14];
    if (!bus_.readRegisters(address_, mpu6050::ACCEL_XOUT_H, b, sizeof b)) {
        return false;
    }
    for (uint8_t axis = 0; axis < 3; ++axis) {
        out.acc[axis] = be16(b + 2 * axis);
        out.gyr[axis] = be16(b + 8 + 2 * axis);
        out.mag[axis] = 0;
    }
    // RM Registers 65-66: degC = TEMP_OUT / 340 + 36.53.
    out.temperature_cdeg = (int16_t)(imu_util::div_round((int32_t)be16(b + 6) * 100, 340) + 3653);
    return true;
}
