// ICM-20948 + AK09916 driver; register citations in imu_icm20948.h.
#include "imu_icm20948.h"

#include "bodypad_protocol.h"

using imu_util::be16;
using imu_util::le16;

namespace {

// DS, GYRO_CONFIG_1 GYRO_FS_SEL 0..3 and ACCEL_CONFIG ACCEL_FS_SEL 0..3.
const uint16_t GYRO_RANGES_DPS[] = {250, 500, 1000, 2000};
const uint16_t ACCEL_RANGES_G[] = {2, 4, 8, 16};

// DS, gyroscope and accelerometer filter tables (FCHOICE = 1), DLPFCFG 1..6: 3-dB bandwidth in
// Hz, rounded down. The sample-rate dividers only apply with FCHOICE = 1 and 0 < DLPFCFG < 7.
const uint16_t GYRO_DLPF_BW_HZ[] = {151, 119, 51, 23, 11, 5};
const uint16_t ACCEL_DLPF_BW_HZ[] = {246, 111, 50, 23, 11, 5};
const uint32_t GYRO_BASE_RATE_MHZ = 1100000;  // 1.1 kHz, in mHz
const uint32_t ACCEL_BASE_RATE_MHZ = 1125000; // 1.125 kHz, in mHz

uint8_t widest_below_nyquist(const uint16_t *bw, uint16_t odr_hz)
{
    for (uint8_t i = 0; i < 6; ++i) {
        if ((uint32_t)bw[i] * 2u <= odr_hz) {
            return (uint8_t)(i + 1);
        }
    }
    return 6;
}

// Divider giving the rate nearest to odr_hz from base_mhz / (1 + div).
uint32_t nearest_div(uint32_t base_mhz, uint16_t odr_hz, uint32_t max_div)
{
    uint32_t best = 0;
    uint32_t best_err = 0xFFFFFFFFu;
    uint32_t want_mhz = 1000ul * odr_hz; // 32-bit: int is 16 bits on AVR
    uint32_t guess = base_mhz / want_mhz;
    for (uint32_t d = guess > 1u ? guess - 1u : 0u; d <= guess + 1u && d <= max_div; ++d) {
        uint32_t rate_mhz = base_mhz / (1u + d);
        uint32_t err = rate_mhz > want_mhz ? rate_mhz - want_mhz : want_mhz - rate_mhz;
        if (err < best_err) {
            best_err = err;
            best = d;
        }
    }
    return best;
}

} // namespace

bool Icm20948::bank(uint8_t n)
{
    if (bank_ == n) {
        return true;
    }
    if (!write(icm20948::REG_BANK_SEL, (uint8_t)(n << 4))) {
        bank_ = 0xFF;
        return false;
    }
    bank_ = n;
    return true;
}

bool Icm20948::begin(const ImuConfig &config)
{
    using namespace icm20948;
    uint8_t who = 0;

    bank_ = 0xFF;
    if (!bank(0) || !write(PWR_MGMT_1, PWR_DEVICE_RESET)) {
        return false;
    }
    bus_.delayMs(100);
    bank_ = 0; // the reset returns REG_BANK_SEL to bank 0
    if (!bus_.readRegisters(address_, WHO_AM_I, &who, 1) || who != WHO_AM_I_VALUE) {
        return false;
    }
    if (!write(PWR_MGMT_1, PWR_CLKSEL_AUTO)) {
        return false;
    }
    bus_.delayMs(20);
    // All accelerometer and gyroscope axes on, no duty cycling, DMP / FIFO / I2C master off.
    if (!write(PWR_MGMT_2, 0x00) || !write(LP_CONFIG, 0x00) || !write(USER_CTRL, 0x00)) {
        return false;
    }

    uint16_t want_odr = config.odr_hz ? config.odr_hz : 225;
    uint8_t fs = imu_util::pick_at_least(GYRO_RANGES_DPS, 4, config.gyr_range_dps);
    uint8_t afs = imu_util::pick_at_least(ACCEL_RANGES_G, 4, config.acc_range_g);
    gyr_range_dps_ = GYRO_RANGES_DPS[fs];
    acc_range_g_ = (uint8_t)ACCEL_RANGES_G[afs];
    gyro_div_ = (uint8_t)nearest_div(GYRO_BASE_RATE_MHZ, want_odr, 255u);
    accel_div_ = (uint16_t)nearest_div(ACCEL_BASE_RATE_MHZ, want_odr, 4095u);
    // The data-ready interrupt follows the gyroscope; the accelerometer runs at its nearest rate
    // (the two bases differ, 1.1 vs 1.125 kHz) and the newest accelerometer value is read with each
    // gyroscope sample. The node announces the gyroscope rate.
    odr_hz_ = (uint16_t)((GYRO_BASE_RATE_MHZ / (1u + gyro_div_) + 500u) / 1000u);
    gyro_config_1_ = (uint8_t)((widest_below_nyquist(GYRO_DLPF_BW_HZ, want_odr) << 3) | (fs << 1) | 1u);
    accel_config_ = (uint8_t)((widest_below_nyquist(ACCEL_DLPF_BW_HZ, want_odr) << 3) | (afs << 1) | 1u);

    bool ok = bank(2) && write(GYRO_SMPLRT_DIV, gyro_div_) && write(GYRO_CONFIG_1, gyro_config_1_) &&
              write(ACCEL_SMPLRT_DIV_1, (uint8_t)(accel_div_ >> 8)) &&
              write(ACCEL_SMPLRT_DIV_2, (uint8_t)(accel_div_ & 0xFFu)) && write(ACCEL_CONFIG, accel_config_) &&
              write(ODR_ALIGN_EN, 0x01) && // start both sensors' ODR counters together
              bank(0) && write(INT_PIN_CFG, INT_PIN_CFG_VALUE) && write(INT_ENABLE_1, INT_RAW_DATA_0_RDY);
    if (!ok) {
        return false;
    }

    // The AK09916 through bypass: soft reset, identity, continuous 100 Hz.
    uint8_t wia2 = 0;
    mag_ok_ = bus_.writeRegister(AK_ADDRESS, AK_CNTL3, 0x01);
    bus_.delayMs(10);
    mag_ok_ = mag_ok_ && bus_.readRegisters(AK_ADDRESS, AK_WIA2, &wia2, 1) && wia2 == AK_WIA2_VALUE &&
              bus_.writeRegister(AK_ADDRESS, AK_CNTL2, AK_MODE_CONT_100HZ);
    bus_.delayMs(10);
    return mag_ok_;
}

bool Icm20948::dataReady()
{
    uint8_t status = 0;
    return bank(0) && bus_.readRegisters(address_, icm20948::INT_STATUS_1, &status, 1) &&
           (status & icm20948::INT_RAW_DATA_0_RDY);
}

void Icm20948::magToImuAxes(const int16_t raw[3], int16_t out[3])
{
    // DS "Orientation of Axes": the magnetometer's X is the accelerometer's X, its Y and Z point
    // the opposite way. PROTOCOL.md section 4 wants the magnetometer in the IMU's axes.
    const int16_t imu_axes[3] = {raw[0], imu_util::neg16(raw[1]), imu_util::neg16(raw[2])};
    for (uint8_t axis = 0; axis < 3; ++axis) {
        int32_t nT = (int32_t)imu_axes[axis] * icm20948::AK_NT_PER_LSB;
        out[axis] = bp_mag_nT_to_counts(nT, icm20948::MAG_RANGE_UT);
    }
}

bool Icm20948::readMag(int16_t out[3])
{
    using namespace icm20948;
    uint8_t st1 = 0;
    uint8_t b[8]; // HXL..HZH, TMPS, ST2
    if (!bus_.readRegisters(AK_ADDRESS, AK_ST1, &st1, 1)) {
        return false;
    }
    if (!(st1 & AK_ST1_DRDY)) {
        return true; // no new measurement (100 Hz): keep the last one
    }
    // Reading through ST2 ends the read cycle and releases the data registers (AK, ST2).
    if (!bus_.readRegisters(AK_ADDRESS, AK_HXL, b, sizeof b)) {
        return false;
    }
    int16_t raw[3] = {le16(b), le16(b + 2), le16(b + 4)};
    if (b[7] & AK_ST2_HOFL) {
        // Overflow: the data is not valid; report it at the saturation marks (PROTOCOL.md section 6).
        for (uint8_t axis = 0; axis < 3; ++axis) {
            raw[axis] = raw[axis] < 0 ? (int16_t)-32768 : (int16_t)32767;
        }
    }
    magToImuAxes(raw, out);
    return true;
}

bool Icm20948::read(ImuSample &out)
{
    // One burst from ACCEL_XOUT_H: accel x, y, z, gyro x, y, z, temperature, big-endian.
    uint8_t b[14];
    if (!bank(0) || !bus_.readRegisters(address_, icm20948::ACCEL_XOUT_H, b, sizeof b)) {
        return false;
    }
    for (uint8_t axis = 0; axis < 3; ++axis) {
        out.acc[axis] = be16(b + 2 * axis);
        out.gyr[axis] = be16(b + 6 + 2 * axis);
    }
    // DS, TEMP_OUT: degC = (TEMP_OUT - RoomTemp_Offset) / 333.87 + 21, offset 0.
    out.temperature_cdeg = (int16_t)(imu_util::div_round((int32_t)be16(b + 12) * 10000, 33387) + 2100);
    if (mag_ok_ && !readMag(last_mag_)) {
        return false;
    }
    for (uint8_t axis = 0; axis < 3; ++axis) {
        out.mag[axis] = last_mag_[axis];
    }
    return true;
}
