<?xml version="1.0" encoding="utf-8"?>
<!DOCTYPE cables SYSTEM "../../../templates/cables.dtd">
<cables default_cable_set="vertebrae">
  <cable_set id="vertebrae">
    <cable_ideal name="cable 1" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.18 0.0 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.12 0.0 0.05</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 2" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.1273 0.1273 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0849 0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.0849 0.0849 0.2</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 3" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.0 0.18 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0 0.12 0.05</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.01 0.12 0.06</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.0 0.11 0.08</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 4" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.1273 0.1273 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.0849 0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.0849 0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>-0.0849 0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>-0.0849 0.0849 0.2</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 5" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.18 0.0 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.12 0.0 0.05</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.13 0.0 0.06</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>-0.12 -0.01 0.08</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>-0.12 0.0 0.1</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>-0.14 0.0 0.07</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 6" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.1273 -0.1273 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.0849 -0.0849 0.2</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 7" attachment_reference="com">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>-0.0 -0.18 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>-0.0 -0.12 0.05</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>-0.01 -0.12 0.06</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="cable 8" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>500</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.1273 -0.1273 -0.05</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.0849 -0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.0849 -0.0849 0.2</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.0849 -0.0849 0.2</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="short 1" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>300</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>0</link>
          <location>0.0 -0.15 0.0</location>
        </attachment>
        <attachment>
          <link>1</link>
          <location>0.1 0.05 0.12</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="short 2" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>300</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>1</link>
          <location>0.0 -0.15 0.1</location>
        </attachment>
        <attachment>
          <link>2</link>
          <location>0.1 0.05 0.12</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="short 3" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>300</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>2</link>
          <location>0.0 -0.15 0.1</location>
        </attachment>
        <attachment>
          <link>3</link>
          <location>0.1 0.05 0.12</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="short 4" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>300</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>3</link>
          <location>0.0 -0.15 0.1</location>
        </attachment>
        <attachment>
          <link>4</link>
          <location>0.1 0.05 0.12</location>
        </attachment>
      </attachments>
    </cable_ideal>
    <cable_ideal name="short 5" attachment_reference="joint">
      <properties>
        <force_min>0</force_min>
        <force_max>300</force_max>
      </properties>
      <attachments>
        <attachment>
          <link>4</link>
          <location>0.0 -0.15 0.1</location>
        </attachment>
        <attachment>
          <link>5</link>
          <location>0.1 0.05 0.12</location>
        </attachment>
      </attachments>
    </cable_ideal>
  </cable_set>
</cables>
